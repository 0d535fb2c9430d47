<!-- normalmap in the 0.6 dialect over a diffuse BSDF (0.6 names: the map and reflectance). -->
<bsdf version="0.6.0" type="normalmap">
    <texture name="normalmap" type="bitmap">
        <string name="filename" value="normalmap-4x4.exr"/>
        <boolean name="raw" value="true"/>
    </texture>
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.6, 0.6, 0.6"/>
    </bsdf>
</bsdf>
