<!-- Rough conductor in the 0.6 dialect: anisotropic GGX by alphaU / alphaV, copper named (Mitsuba 3 reads a 0.6 file without a material as its own default, a perfect mirror, not 0.6's copper). -->
<bsdf version="0.6.0" type="roughconductor">
    <string name="distribution" value="ggx"/>
    <float name="alphaU" value="0.05"/>
    <float name="alphaV" value="0.4"/>
    <string name="material" value="Cu"/>
</bsdf>
