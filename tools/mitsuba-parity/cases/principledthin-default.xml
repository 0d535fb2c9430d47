<!-- principledthin with Mitsuba's defaults: spec_trans 0 leaves only the diffuse lobe (with retro-reflection), the same from both faces. -->
<bsdf version="3.0.0" type="principledthin"/>
