<!-- Rough dielectric, GGX alpha 0.1, default BK7/air: reflection and transmission, viewer outside and inside. -->
<bsdf version="3.0.0" type="roughdielectric">
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.1"/>
</bsdf>
