<!-- principled as a pure diffuse: specular 0 (eta 1) removes the specular lobe, leaving Burley's diffuse with its roughness-dependent retro-reflection. -->
<bsdf version="3.0.0" type="principled">
    <rgb name="base_color" value="0.7, 0.45, 0.2"/>
    <float name="roughness" value="0.8"/>
    <float name="specular" value="0"/>
</bsdf>
