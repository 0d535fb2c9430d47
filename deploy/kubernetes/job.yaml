# The passes of a split render as a Kubernetes Indexed Job: pod k renders pass k+1 of N to the
# shared volume /out and, evicted (SIGTERM), saves its checkpoint; the retried pod resumes it.
# Edit the four values marked PARAM (scene, spp, N in two places, image), then:
#   kubectl apply -f deploy/kubernetes/job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/skyport-passes
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
# Every pass must use the same scene, options, --spp and --seed: `skyport merge` names any
# difference. Building the image: deploy/README.md.
apiVersion: batch/v1
kind: Job
metadata:
  name: skyport-passes
spec:
  completionMode: Indexed
  completions: 16            # PARAM: N
  parallelism: 16
  backoffLimit: 32           # retries of evicted / failed pods, all indices together
  template:
    spec:
      restartPolicy: OnFailure
      terminationGracePeriodSeconds: 60   # time to finish the rows in flight and save
      securityContext: {fsGroup: 10001}
      containers:
        - name: render
          image: skyport:latest   # PARAM: the image built from Containerfile, as your cluster pulls it
          env:
            - {name: SCENE, value: /scenes/scene.xml}  # PARAM
            - {name: SPP, value: "4096"}               # PARAM
            - {name: PASSES, value: "16"}              # PARAM: N, as completions above
          command: ["sh", "-c"]
          # exec: skyport is PID 1's only process and gets SIGTERM itself. Exit 130 (stopped,
          # checkpoint saved) is a failure to Kubernetes, so OnFailure restarts the pod, which
          # resumes; the Job completes only when every index has exited 0.
          args:
            - I=$((JOB_COMPLETION_INDEX + 1));
              exec skyport render "$SCENE" --spp "$SPP" --seed 0 --pass "$I/$PASSES" --quiet
              -o "/out/pass-$I.exr" --resume "/out/pass-$I.exr.state" --checkpoint-interval 5m
          volumeMounts: [{name: out, mountPath: /out}, {name: scenes, mountPath: /scenes, readOnly: true}]
      volumes:
        - {name: out, persistentVolumeClaim: {claimName: skyport-out}}
        - {name: scenes, persistentVolumeClaim: {claimName: skyport-scenes}}
