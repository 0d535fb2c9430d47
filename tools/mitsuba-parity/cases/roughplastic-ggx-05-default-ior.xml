<!-- Rough plastic with Mitsuba 3's default index (polypropylene) and a rough coat, GGX alpha 0.5. -->
<bsdf version="3.0.0" type="roughplastic">
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.5"/>
    <rgb name="diffuse_reflectance" value="0.3, 0.6, 0.9"/>
    <rgb name="specular_reflectance" value="0.8, 0.8, 0.8"/>
</bsdf>
