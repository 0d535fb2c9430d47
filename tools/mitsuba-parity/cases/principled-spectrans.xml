<!-- principled glass-like: spec_trans 0.9 with eta 1.45, roughness 0.3: rough dielectric reflection and transmission seen from outside and from inside (the two viewers behind), plus a little diffuse. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.9, 0.95, 0.8"/>
    <float name="spec_trans" value="0.9"/>
    <float name="eta" value="1.45"/>
    <float name="roughness" value="0.3"/>
</bsdf>
