<!-- principled with a glossy clearcoat (GTR1, alpha from clearcoat_gloss) over a rough diffuse-and-specular base; clearcoat sampled at twice the default rate. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.6, 0.1, 0.1"/>
    <float name="roughness" value="0.6"/>
    <float name="clearcoat" value="0.9"/>
    <float name="clearcoat_gloss" value="0.7"/>
    <float name="clearcoat_sampling_rate" value="2"/>
</bsdf>
