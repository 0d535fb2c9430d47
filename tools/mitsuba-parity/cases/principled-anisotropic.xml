<!-- principled anisotropic: mostly metallic with spec_tint; anisotropic 0.8 stretches the GGX lobe along the tangent (dp_du = x here), roughness 0.45. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.3, 0.5, 0.8"/>
    <float name="metallic" value="0.6"/>
    <float name="roughness" value="0.45"/>
    <float name="anisotropic" value="0.8"/>
    <float name="spec_tint" value="0.4"/>
    <float name="specular" value="0.7"/>
</bsdf>
