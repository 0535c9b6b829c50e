<scene version="3.0.0">
  <!-- A thin lens: rays from points of the aperture meet on the plane in focus. -->
  <sensor type="thinlens">
    <float name="fov" value="40"/>
    <float name="aperture_radius" value="0.3"/>
    <float name="focus_distance" value="4"/>
    <transform name="to_world">
      <lookat origin="-1, 0.5, 3" target="0, 0, 0" up="0, 1, 0.2"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="64"/>
      <integer name="height" value="64"/>
    </film>
  </sensor>
</scene>
