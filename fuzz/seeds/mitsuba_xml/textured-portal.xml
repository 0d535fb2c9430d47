<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0.5, 0.5, 3" target="0.5, 0.5, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="gaussian"/></film>
    </sensor>
    <texture type="bitmap" id="tex"><string name="filename" value="tex.png"/><string name="filter_type" value="nearest"/></texture>
    <bsdf type="roughconductor" id="metal"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
    <shape type="obj"><string name="filename" value="quad.obj"/>
        <bsdf type="diffuse"><ref name="reflectance" id="tex"/></bsdf></shape>
    <shape type="ply"><string name="filename" value="quad.ply"/><ref id="metal"/>
        <transform name="to_world"><rotate x="1" angle="90"/></transform></shape>
    <shape type="rectangle"><bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
    <emitter type="envmap"><string name="filename" value="env.exr"/><float name="scale" value="2"/></emitter>
    <emitter type="portal"><transform name="to_world"><translate value="0, 0, 1"/></transform></emitter>
</scene>
