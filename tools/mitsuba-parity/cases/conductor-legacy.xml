<!-- Smooth conductor in the 0.6 dialect with explicit eta/k and a tinted specularReflectance. -->
<bsdf version="0.6.0" type="conductor">
    <rgb name="eta" value="0.2, 0.9, 1.1"/>
    <rgb name="k" value="3.9, 2.4, 2.2"/>
    <rgb name="specularReflectance" value="0.9, 0.8, 0.7"/>
</bsdf>
