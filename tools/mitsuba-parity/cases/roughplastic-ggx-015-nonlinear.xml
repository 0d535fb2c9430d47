<!-- Rough plastic as the issue measured it (+1.3% on a sphere): GGX alpha 0.15, nonlinear, reflectance 0.8. -->
<bsdf version="3.0.0" type="roughplastic">
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.15"/>
    <boolean name="nonlinear" value="true"/>
    <rgb name="diffuse_reflectance" value="0.8, 0.8, 0.8"/>
</bsdf>
