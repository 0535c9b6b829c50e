<scene version="3.0.0">
  <!-- A 35 mm focal length (a diagonal field of view) and look-at transforms without up. -->
  <sensor type="perspective">
    <string name="focal_length" value="35mm"/>
    <transform name="to_world">
      <lookat origin="0, 0, -3" target="0.2, 0.1, 0"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="100"/>
      <integer name="height" value="60"/>
    </film>
  </sensor>
  <shape type="rectangle" id="s0">
    <transform name="to_world">
      <scale x="2" y="0.5"/>
      <lookat origin="1, 1, 1" target="2, 0, 3"/>
    </transform>
  </shape>
</scene>
