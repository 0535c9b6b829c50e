<scene version="3.0.0">
  <!-- fov_axis larger on a 50 x 30 film. -->
  <sensor type="perspective">
    <float name="fov" value="50"/>
    <string name="fov_axis" value="larger"/>
    <transform name="to_world">
      <rotate z="1" angle="15"/>
      <translate z="2"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="50"/>
      <integer name="height" value="30"/>
    </film>
  </sensor>
</scene>
