<!-- blendbsdf of a diffuse and a rough (GGX 0.2) gold conductor, constant weight 0.3 (0.7 diffuse); both one-sided, so black from behind. -->
<bsdf version="3.0.0" type="blendbsdf">
    <float name="weight" value="0.3"/>
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.8, 0.3, 0.2"/>
    </bsdf>
    <bsdf type="roughconductor">
        <string name="material" value="Au"/>
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.2"/>
    </bsdf>
</bsdf>
