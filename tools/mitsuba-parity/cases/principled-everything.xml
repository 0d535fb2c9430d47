<!-- principled with every lobe and parameter at once, incl. transmission from both sides, anisotropy, tint, sheen, flatness, clearcoat and non-default sampling rates. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.8, 0.5, 0.3"/>
    <float name="roughness" value="0.35"/>
    <float name="anisotropic" value="0.5"/>
    <float name="metallic" value="0.2"/>
    <float name="spec_trans" value="0.4"/>
    <float name="specular" value="0.6"/>
    <float name="spec_tint" value="0.4"/>
    <float name="sheen" value="0.3"/>
    <float name="sheen_tint" value="0.2"/>
    <float name="flatness" value="0.3"/>
    <float name="clearcoat" value="0.6"/>
    <float name="clearcoat_gloss" value="0.3"/>
    <float name="diffuse_reflectance_sampling_rate" value="0.7"/>
    <float name="main_specular_sampling_rate" value="1.3"/>
    <float name="clearcoat_sampling_rate" value="0.5"/>
</bsdf>
