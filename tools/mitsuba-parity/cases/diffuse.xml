<!-- Lambertian, one-sided: black from behind. -->
<bsdf version="3.0.0" type="diffuse">
    <rgb name="reflectance" value="0.2, 0.5, 0.8"/>
</bsdf>
