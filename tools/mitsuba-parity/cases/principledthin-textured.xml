<!-- principledthin with a textured base colour, roughness (raw grey map) and eta from a texture (a grey map read as a float, so eta in (0, 1]: light is taken from inside a denser medium, and the Schlick weight uses the transmitted angle). -->
<bsdf version="3.0.0" type="principledthin">
    <texture name="base_color" type="bitmap">
        <string name="filename" value="principled-color.png"/>
    </texture>
    <texture name="roughness" type="bitmap">
        <string name="filename" value="principled-grey.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <texture name="eta" type="bitmap">
        <string name="filename" value="principled-grey.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <float name="spec_trans" value="0.7"/>
    <float name="spec_tint" value="0.3"/>
    <float name="diff_trans" value="0.5"/>
</bsdf>
