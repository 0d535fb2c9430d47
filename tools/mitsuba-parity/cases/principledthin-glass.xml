<!-- principledthin as a rough thin pane: spec_trans 0.9, anisotropic 0.5, eta 1.33 (the transmission's roughness scaled by 0.65 eta - 0.35), non-default sampling rates. -->
<bsdf version="3.0.0" type="principledthin">
    <rgb name="base_color" value="0.9, 0.8, 0.95"/>
    <float name="roughness" value="0.35"/>
    <float name="anisotropic" value="0.5"/>
    <float name="spec_trans" value="0.9"/>
    <float name="diff_trans" value="0.4"/>
    <float name="eta" value="1.33"/>
    <float name="specular_reflectance_sampling_rate" value="0.5"/>
    <float name="specular_transmittance_sampling_rate" value="2"/>
    <float name="diffuse_reflectance_sampling_rate" value="1.5"/>
    <float name="diffuse_transmittance_sampling_rate" value="0.7"/>
</bsdf>
