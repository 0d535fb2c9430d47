<!-- blendbsdf of a two-sided diffuse and a GGX 0.3 rough dielectric, weight 0.6: mixed sidedness (the viewer behind sees the diffuse's back and the glass's inside). -->
<bsdf version="3.0.0" type="blendbsdf">
    <float name="weight" value="0.6"/>
    <bsdf type="twosided">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.5, 0.7"/>
        </bsdf>
    </bsdf>
    <bsdf type="roughdielectric">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.3"/>
    </bsdf>
</bsdf>
