<!-- twosided(bumpmap(diffuse)) with a steeper bump (scale 0.2). -->
<bsdf version="3.0.0" type="twosided">
    <bsdf type="bumpmap">
        <texture type="bitmap">
            <string name="filename" value="height-4x4.exr"/>
            <boolean name="raw" value="true"/>
        </texture>
        <float name="scale" value="0.2"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.4"/>
        </bsdf>
    </bsdf>
</bsdf>
