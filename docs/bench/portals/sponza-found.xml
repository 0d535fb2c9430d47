<?xml version="1.0" encoding="utf-8"?>
<!--
  Portals found by `skyport portals` for ../shared/scenes/sponza/scene.xml (32768 camera paths, seed 8030029660491245427):
  0.40% of the sky light reaching the camera crosses none of them.
  Each portal: the [-1,1]^2 square in local XY, normal local +Z (into the room), mapped by
  to_world (row-major 4x4; columns: half edge p0->p1, half edge p0->p3, unit inward normal, centre).
-->
<scene version="3.0.0">
    <!-- P1: corners -978.6407 1308.392 -237.1067 | 856.5153 1308.392 -237.1067 | 856.5153 1308.392 166.20241 | -978.6407 1308.392 166.20241; inward normal 0 -1 0 -->
    <emitter type="portal" id="portal_P1">
        <transform name="to_world">
            <matrix value="917.578 0 0 -61.062683 0 0 -1 1308.392 0 201.65456 0 -35.452145 0 0 0 1"/>
        </transform>
    </emitter>
</scene>
