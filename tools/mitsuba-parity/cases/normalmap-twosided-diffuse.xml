<!-- twosided(normalmap(diffuse)): from behind, the map is seen mirrored to the back side. -->
<bsdf version="3.0.0" type="twosided">
    <bsdf type="normalmap">
        <texture name="normalmap" type="bitmap">
            <string name="filename" value="normalmap-4x4.exr"/>
            <boolean name="raw" value="true"/>
        </texture>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.5, 0.2"/>
        </bsdf>
    </bsdf>
</bsdf>
