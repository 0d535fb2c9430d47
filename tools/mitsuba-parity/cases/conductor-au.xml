<!-- Smooth conductor by material name (delta only: zero value and pdf, albedo = Fresnel). -->
<bsdf version="3.0.0" type="conductor">
    <string name="material" value="Au"/>
</bsdf>
