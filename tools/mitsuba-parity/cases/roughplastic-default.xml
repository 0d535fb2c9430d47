<!-- Rough plastic with every parameter at Mitsuba 3's default (beckmann, alpha 0.1, polypropylene, reflectance 0.5).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughplastic"/>
