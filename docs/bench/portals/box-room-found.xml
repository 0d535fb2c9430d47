<?xml version="1.0" encoding="utf-8"?>
<!--
  Portals found by `skyport portals` for ../shared/scenes/box-room/scene.xml (32768 camera paths, seed 8030029660491245427):
  0.00% of the sky light reaching the camera crosses none of them.
  Each portal: the [-1,1]^2 square in local XY, normal local +Z (into the room), mapped by
  to_world (row-major 4x4; columns: half edge p0->p1, half edge p0->p3, unit inward normal, centre).
-->
<scene version="3.0.0">
    <!-- P1: corners 3.9991455 0.88728386 3.0126297 | 3.9991455 2.11308 3.0126297 | 3.9991455 2.11308 0.98628306 | 3.9991455 0.88728386 0.98628306; inward normal -1 0 0 -->
    <emitter type="portal" id="portal_P1">
        <transform name="to_world">
            <matrix value="0 0 -1 3.9991455 0.6128981 0 0 1.5001819 0 -1.0131733 0 1.9994564 0 0 0 1"/>
        </transform>
    </emitter>
    <!-- P2: corners 0.98861104 3.0006738 1.4912162 | 2.009632 3.0006738 1.4912162 | 2.009632 3.0006738 2.5095568 | 0.98861104 3.0006738 2.5095568; inward normal 0 -1 0 -->
    <emitter type="portal" id="portal_P2">
        <transform name="to_world">
            <matrix value="0.51051056 0 0 1.4991217 0 0 -1 3.0006738 0 0.5091703 0 2.0003865 0 0 0 1"/>
        </transform>
    </emitter>
</scene>
