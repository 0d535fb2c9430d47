<!-- principledthin as a leaf or lamp shade: diffuse transmission (diff_trans 1.2 of 2), sheen and flatness, a little specular sheet (spec_trans 0.3) with tint. -->
<bsdf version="3.0.0" type="principledthin">
    <rgb name="base_color" value="0.3, 0.6, 0.2"/>
    <float name="roughness" value="0.6"/>
    <float name="spec_trans" value="0.3"/>
    <float name="spec_tint" value="0.5"/>
    <float name="diff_trans" value="1.2"/>
    <float name="sheen" value="0.6"/>
    <float name="sheen_tint" value="0.3"/>
    <float name="flatness" value="0.4"/>
    <float name="eta" value="1.4"/>
</bsdf>
