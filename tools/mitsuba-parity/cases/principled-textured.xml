<!-- principled with textures: an sRGB base colour, roughness from a raw grey map, metallic from the luminance of the sRGB colour map, and a textured (hence always "present") spec_trans. -->
<bsdf version="3.0.0" type="principled">
    <texture name="base_color" type="bitmap">
        <string name="filename" value="principled-color.png"/>
    </texture>
    <texture name="roughness" type="bitmap">
        <string name="filename" value="principled-grey.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <texture name="metallic" type="bitmap">
        <string name="filename" value="principled-color.png"/>
    </texture>
    <texture name="spec_trans" type="bitmap">
        <string name="filename" value="principled-grey.png"/>
    </texture>
    <float name="clearcoat" value="0.5"/>
</bsdf>
