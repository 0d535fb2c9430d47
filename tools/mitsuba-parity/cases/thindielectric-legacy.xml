<!-- Thin dielectric sheet in the 0.6 dialect. -->
<bsdf version="0.6.0" type="thindielectric">
    <string name="intIOR" value="bk7"/>
</bsdf>
