<!-- normalmap over an anisotropic GGX conductor: the 4x4 tangent-space map (made by make_maps.py), bilinear at the table's uv; frame (dp_du, n), invalid normals flipped, bump-terminator shadowing on. -->
<bsdf version="3.0.0" type="normalmap">
    <texture name="normalmap" type="bitmap">
        <string name="filename" value="normalmap-4x4.exr"/>
        <boolean name="raw" value="true"/>
    </texture>
    <bsdf type="roughconductor">
        <string name="material" value="Cu"/>
        <string name="distribution" value="ggx"/>
        <float name="alpha_u" value="0.05"/>
        <float name="alpha_v" value="0.4"/>
    </bsdf>
</bsdf>
