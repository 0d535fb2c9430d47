<!-- Rough dielectric with every parameter at its default (Beckmann, alpha 0.1, BK7 in air).
     parity-tolerance: 7e-3 (Mitsuba's rational fit of Beckmann's masking, two factors of < 0.35%) -->
<bsdf version="3.0.0" type="roughdielectric"/>
