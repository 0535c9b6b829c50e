<scene version="3.0.0">
  <!-- fov_axis diagonal on a 70 x 40 film. -->
  <sensor type="perspective">
    <float name="fov" value="50"/>
    <string name="fov_axis" value="diagonal"/>
    <transform name="to_world">
      <rotate z="1" angle="15"/>
      <translate z="2"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="70"/>
      <integer name="height" value="40"/>
    </film>
  </sensor>
</scene>
