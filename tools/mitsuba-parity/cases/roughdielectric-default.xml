<!-- Rough dielectric with every parameter at its default (Beckmann, alpha 0.1, BK7 in air). -->
<bsdf version="3.0.0" type="roughdielectric"/>
