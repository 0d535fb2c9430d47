<?xml version="1.0" encoding="utf-8"?>
<!--
  Portals found by `skyport portals` for ../shared/scenes/living-room/scene-320x180.xml (32768 camera paths, seed 8030029660491245427):
  0.09% of the sky light reaching the camera crosses none of them.
  Each portal: the [-1,1]^2 square in local XY, normal local +Z (into the room), mapped by
  to_world (row-major 4x4; columns: half edge p0->p1, half edge p0->p3, unit inward normal, centre).
-->
<scene version="3.0.0">
    <!-- P1: corners 2.477728 2.405912 0.58944064 | 3.4128792 2.405912 0.58944064 | 3.4128792 0.7043477 0.58944064 | 2.477728 0.7043477 0.58944064; inward normal 0 0 -1 -->
    <emitter type="portal" id="portal_P1">
        <transform name="to_world">
            <matrix value="0.46757567 0 0 2.9453034 0 -0.8507821 0 1.5551298 0 0 -1 0.58944064 0 0 0 1"/>
        </transform>
    </emitter>
    <!-- P2: corners -0.45880994 0.724906 -2.9707797 | -0.45880994 2.4247847 -2.9707797 | -0.45880994 2.4247847 -2.1059332 | -0.45880994 0.724906 -2.1059332; inward normal 1 0 0 -->
    <emitter type="portal" id="portal_P2">
        <transform name="to_world">
            <matrix value="0 0 1 -0.45880994 0.84993935 0 0 1.5748453 0 0.43242323 0 -2.5383565 0 0 0 1"/>
        </transform>
    </emitter>
    <!-- P3: corners -0.45847112 0.7261753 -1.0203772 | -0.45847112 2.409606 -1.0203772 | -0.45847112 2.409606 -0.16037065 | -0.45847112 0.7261753 -0.16037065; inward normal 0.99999994 0 0 -->
    <emitter type="portal" id="portal_P3">
        <transform name="to_world">
            <matrix value="0 0 0.99999994 -0.45847112 0.84171534 0 0 1.5678906 0 0.43000326 0 -0.5903739 0 0 0 1"/>
        </transform>
    </emitter>
    <!-- P4: corners 0.3356465 2.394597 0.58877105 | 1.1678122 2.394597 0.58877105 | 1.1678122 0.7244692 0.58877105 | 0.3356465 0.7244692 0.58877105; inward normal 0 0 -1 -->
    <emitter type="portal" id="portal_P4">
        <transform name="to_world">
            <matrix value="0.41608286 0 0 0.75172937 0 -0.83506393 0 1.5595331 0 0 -1 0.58877105 0 0 0 1"/>
        </transform>
    </emitter>
    <!-- P5: corners 2.1814022 0.78085786 0.27896106 | 1.6079195 0.8237808 0.25597012 | 1.6244879 0.92173547 0.025566086 | 2.1979706 0.87881255 0.04855703; inward normal -0.05288787 -0.91762054 -0.39392325 -->
    <emitter type="portal" id="portal_P5">
        <transform name="to_world">
            <matrix value="-0.28674138 0.008284211 -0.05288787 1.902945 0.021461457 0.048977345 -0.91762054 0.85129666 -0.011495471 -0.11520202 -0.39392325 0.15226358 0 0 0 1"/>
        </transform>
    </emitter>
</scene>
