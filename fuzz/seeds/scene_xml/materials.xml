<scene version="3.0.0">
  <default name="spp" value="4"/>
  <integrator type="direct"><integer name="shading_samples" value="2"/></integrator>
  <sensor type="perspective">
    <string name="focal_length" value="35mm"/>
    <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="tent"/></film>
  </sensor>
  <bsdf type="twosided" id="wall"><bsdf type="diffuse"><rgb name="reflectance" value="0.7 0.6 0.5"/></bsdf></bsdf>
  <bsdf type="dielectric" id="glass"><string name="int_ior" value="water"/></bsdf>
  <bsdf type="roughconductor" id="gold"><string name="material" value="Au"/><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf>
  <bsdf type="plastic" id="red"><rgb name="diffuse_reflectance" value="0.8, 0.1, 0.1"/></bsdf>
  <shape type="rectangle"><ref id="wall"/><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/><translate y="-1"/></transform></shape>
  <shape type="sphere"><point name="center" value="-1, 0, 0"/><float name="radius" value="0.5"/><ref id="glass"/></shape>
  <shape type="cube"><ref id="gold"/><transform name="to_world"><scale value="0.4"/></transform></shape>
  <shape type="disk"><ref id="red"/><transform name="to_world"><translate x="1"/></transform></shape>
  <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="5"/></emitter><transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform></shape>
  <emitter type="point"><point name="position" value="0, 3, 0"/><rgb name="intensity" value="10"/></emitter>
  <emitter type="directional"><vector name="direction" value="0, -1, -1"/></emitter>
  <emitter type="constant"><rgb name="radiance" value="0.1"/></emitter>
</scene>
