<!-- Lambertian in the 0.6 dialect, two-sided. -->
<bsdf version="0.6.0" type="twosided">
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.35, 0.5, 0.65"/>
    </bsdf>
</bsdf>
