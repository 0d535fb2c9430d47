# The merge of the passes of job.yaml, once that Job is complete (Kubernetes has no afterok
# between Jobs: wait for it, then apply this):
#   kubectl wait --for=condition=complete --timeout=24h job/skyport-passes
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
# Writes /out/final.exr, bit for bit the single-machine render (each pass's .state is beside it).
apiVersion: batch/v1
kind: Job
metadata:
  name: skyport-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      securityContext: {fsGroup: 10001}
      containers:
        - name: merge
          image: skyport:latest   # PARAM: as in job.yaml
          env:
            - {name: PASSES, value: "16"}          # PARAM: N, as in job.yaml
          command: ["sh", "-c"]
          # The passes by name, not a glob: a missing pass is an error.
          args:
            - set -- ; i=1; while [ "$i" -le "$PASSES" ]; do set -- "$@" "/out/pass-$i.exr"; i=$((i + 1)); done;
              exec skyport merge "$@" -o /out/final.exr
          volumeMounts: [{name: out, mountPath: /out}]
      volumes:
        - {name: out, persistentVolumeClaim: {claimName: skyport-out}}
