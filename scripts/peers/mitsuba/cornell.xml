<!-- Diffuse box with colour bleeding for scripts/compare-mitsuba: the Mitsuba 3 form of
     cornell.toml, same geometry, materials and light in the same right-handed coordinates.
     Parameters (pass with -D or mi.load_file keywords): spp, width, height, max_depth (Mitsuba
     counts path vertices: illum's max_depth D is D + 2 here), rr_depth (Russian roulette from
     this vertex on; 4 = after illum's third bounce, as illum does). -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="256"/>
    <default name="height" value="256"/>
    <default name="max_depth" value="8"/>
    <default name="rr_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1, 3.4" target="0, 1, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <!-- box filter: each sample lands in its own pixel, as in illum (hdrfilm's default is a
             Gaussian that spreads samples over neighbours) -->
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- illum Ld = 0.5 with attenuation [0, 0, 1]: intensity π·0.5 -->
    <emitter type="point">
        <point name="position" x="0" y="1.6" z="0"/>
        <rgb name="intensity" value="1.5707963267948966"/>
    </emitter>

    <!-- Mitsuba's BSDFs shade only the side the normal points to; twosided matches illum's
         two_sided = true -->
    <bsdf type="twosided" id="white">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.73, 0.73, 0.73"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="red">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.63, 0.06, 0.05"/></bsdf>
    </bsdf>
    <bsdf type="twosided" id="green">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.12, 0.45, 0.09"/></bsdf>
    </bsdf>

    <!-- a rectangle is [-1, 1]² in the z = 0 plane, normal +z -->
    <shape type="rectangle">   <!-- floor, y = 0 -->
        <transform name="to_world"><rotate x="1" angle="-90"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">   <!-- ceiling, y = 2 -->
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">   <!-- back wall, z = -1 -->
        <transform name="to_world"><translate y="1" z="-1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle">   <!-- left wall, x = -1 -->
        <transform name="to_world"><rotate y="1" angle="90"/><translate x="-1" y="1"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle">   <!-- right wall, x = 1 -->
        <transform name="to_world"><rotate y="1" angle="-90"/><translate x="1" y="1"/></transform>
        <ref id="green"/>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.45" y="0.4" z="-0.3"/>
        <float name="radius" value="0.4"/>
        <ref id="white"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.5" y="0.3" z="0.35"/>
        <float name="radius" value="0.3"/>
        <ref id="white"/>
    </shape>
</scene>
