<scene version="3.0.0">
  <!-- A camera placed by rotations and a translation, fov across y, a tall film. -->
  <sensor type="perspective">
    <float name="fov" value="60"/>
    <string name="fov_axis" value="y"/>
    <float name="near_clip" value="0.1"/>
    <transform name="to_world">
      <rotate y="1" angle="150"/>
      <rotate x="1" angle="-10"/>
      <translate x="0.5" y="1" z="-4"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="40"/>
      <integer name="height" value="80"/>
    </film>
  </sensor>
  <shape type="disk" id="s0">
    <transform name="to_world">
      <scale value="2"/>
      <rotate x="1" angle="60"/>
      <rotate z="1" angle="20"/>
      <translate y="-1"/>
    </transform>
  </shape>
  <shape type="cube" id="s1">
    <transform name="to_world">
      <matrix value="0.8 0 0.6  0 1 0  -0.6 0 0.8"/>
      <scale x="1" y="0.5" z="1"/>
      <translate value="1, 2, 3"/>
    </transform>
  </shape>
</scene>
