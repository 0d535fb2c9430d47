<!-- principled with every parameter at Mitsuba's default (base_color 0.5, roughness 0.5, specular 0.5): diffuse with retro-reflection plus the GGX dielectric reflection. -->
<bsdf version="3.0.0" type="principled"/>
