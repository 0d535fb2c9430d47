<!-- principled cloth-like: full sheen, half tinted, on a rough base with flatness 0.5 (half of the diffuse is the fake subsurface). -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.2, 0.5, 0.3"/>
    <float name="roughness" value="0.9"/>
    <float name="sheen" value="1"/>
    <float name="sheen_tint" value="0.5"/>
    <float name="flatness" value="0.5"/>
</bsdf>
