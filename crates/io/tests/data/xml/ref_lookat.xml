<scene version="3.0.0">
  <!-- A look-at camera, box filter, and transform chains on four shapes. -->
  <sensor type="perspective">
    <float name="fov" value="45"/>
    <transform name="to_world">
      <lookat origin="1, 2, 5" target="0, 0.5, 0" up="0, 1, 0"/>
    </transform>
    <film type="hdrfilm">
      <integer name="width" value="64"/>
      <integer name="height" value="48"/>
      <rfilter type="box"/>
    </film>
  </sensor>
  <shape type="cube" id="s0">
    <transform name="to_world">
      <scale x="0.5" y="1" z="2"/>
      <rotate value="1, 1, 0" angle="30"/>
      <translate x="1" y="0" z="-2"/>
    </transform>
  </shape>
  <shape type="sphere" id="s1">
    <point name="center" x="1" y="2" z="3"/>
    <float name="radius" value="0.5"/>
    <transform name="to_world">
      <rotate y="1" angle="45"/>
      <translate value="0.5 -1 0"/>
    </transform>
  </shape>
  <shape type="rectangle" id="s2">
    <transform name="to_world">
      <matrix value="0.5 0.2 0 1  0 1 0.3 2  0.1 0 2 -1  0 0 0 1"/>
    </transform>
  </shape>
  <shape type="obj" id="s3">
    <string name="filename" value="tetra.obj"/>
    <transform name="to_world">
      <scale value="2"/>
      <rotate z="1" angle="90"/>
      <translate x="-1" y="0.5" z="0.25"/>
    </transform>
  </shape>
</scene>
