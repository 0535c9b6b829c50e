<scene version="3.0.0">
  <!-- fov_axis smaller on a 80 x 30 film. -->
  <sensor type="perspective">
    <float name="fov" value="50"/>
    <string name="fov_axis" value="smaller"/>
    <transform name="to_world">
      <rotate z="1" angle="15"/>
      <translate z="2"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="80"/>
      <integer name="height" value="30"/>
    </film>
  </sensor>
</scene>
