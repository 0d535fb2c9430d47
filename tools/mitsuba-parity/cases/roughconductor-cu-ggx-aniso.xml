<!-- Rough conductor, copper, anisotropic GGX: alpha_u 0.05 along the first tangent (dp_du = x), alpha_v 0.4. -->
<bsdf version="3.0.0" type="roughconductor">
    <string name="material" value="Cu"/>
    <string name="distribution" value="ggx"/>
    <float name="alpha_u" value="0.05"/>
    <float name="alpha_v" value="0.4"/>
</bsdf>
