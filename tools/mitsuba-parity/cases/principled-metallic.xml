<!-- principled fully metallic and fairly rough: GGX reflection with Schlick's Fresnel from the base colour as R0. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.95, 0.64, 0.37"/>
    <float name="metallic" value="1"/>
    <float name="roughness" value="0.35"/>
</bsdf>
