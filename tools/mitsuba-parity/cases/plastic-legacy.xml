<!-- Smooth plastic in the 0.6 dialect (camelCase names), nonlinear. -->
<bsdf version="0.6.0" type="plastic">
    <rgb name="diffuseReflectance" value="0.7, 0.2, 0.1"/>
    <string name="intIOR" value="polypropylene"/>
    <boolean name="nonlinear" value="true"/>
</bsdf>
