<!-- blendbsdf of two delta-only BSDFs (a smooth dielectric and a smooth gold conductor), weight 0.35: the lobe choice and delta weights under a blend. -->
<bsdf version="3.0.0" type="blendbsdf">
    <float name="weight" value="0.35"/>
    <bsdf type="dielectric">
        <float name="int_ior" value="1.6"/>
    </bsdf>
    <bsdf type="conductor">
        <string name="material" value="Au"/>
    </bsdf>
</bsdf>
