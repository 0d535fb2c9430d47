<!-- Textured Lambertian: a 4x4 sRGB bitmap, bilinearly filtered, read at uv (0.3, 0.6). -->
<bsdf version="3.0.0" type="diffuse">
    <texture type="bitmap" name="reflectance">
        <string name="filename" value="checker-4x4.png"/>
    </texture>
</bsdf>
