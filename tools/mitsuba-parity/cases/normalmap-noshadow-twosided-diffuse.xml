<!-- normalmap(twosided(diffuse)) without the shadowing term and without flipping invalid normals: the two-sided test runs in the perturbed frame. -->
<bsdf version="3.0.0" type="normalmap">
    <texture name="normalmap" type="bitmap">
        <string name="filename" value="normalmap-4x4.exr"/>
        <boolean name="raw" value="true"/>
    </texture>
    <boolean name="use_shadowing_function" value="false"/>
    <boolean name="flip_invalid_normals" value="false"/>
    <bsdf type="twosided">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.3, 0.6, 0.9"/>
        </bsdf>
    </bsdf>
</bsdf>
