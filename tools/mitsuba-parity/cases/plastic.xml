<!-- Smooth plastic (delta specular coat over a diffuse base), Mitsuba 3 names. -->
<bsdf version="3.0.0" type="plastic">
    <rgb name="diffuse_reflectance" value="0.1, 0.27, 0.36"/>
    <float name="int_ior" value="1.9"/>
</bsdf>
