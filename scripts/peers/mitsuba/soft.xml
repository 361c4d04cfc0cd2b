<!-- Soft shadows and a glass caustic for scripts/compare-mitsuba: the Mitsuba 3 form of
     soft.toml (same coordinates). Parameters: spp, width, height, max_depth (illum's D is
     D + 2 here: Mitsuba counts path vertices), rr_depth (4 = illum's roulette after 3 bounces). -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="192"/>
    <default name="height" value="144"/>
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
            <lookat origin="0, 2.2, 5" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- illum's quad light: corner c, edges u, v. The rectangle is [-1, 1]² in z = 0 facing +z;
         the matrix's columns are u/2, v/2, the unit normal u × v / |u × v| and the centre
         c + (u + v)/2, so it covers the quad and emits toward u × v = -y. -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0.5 0 0 -0.3   0 0 -1 3   0 0.5 0 0   0 0 0 1"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="6, 6, 6"/></emitter>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>   <!-- a light reflects nothing -->
    </shape>

    <shape type="sphere">   <!-- illum's sphere light -->
        <point name="center" x="1.6" y="1.2" z="1.2"/>
        <float name="radius" value="0.2"/>
        <emitter type="area"><rgb name="radiance" value="20, 16, 10"/></emitter>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
    </shape>

    <shape type="rectangle">   <!-- floor: x, z in [-5, 5], y = 0 -->
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-1" y="0.5" z="0.2"/>
        <float name="radius" value="0.5"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.3, 0.75"/></bsdf>
        </bsdf>
    </shape>

    <!-- glass: exact Fresnel reflection and refraction, ior 1.5 inside, 1 outside -->
    <shape type="sphere">
        <point name="center" x="0.8" y="0.51" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
            <float name="ext_ior" value="1"/>
        </bsdf>
    </shape>
</scene>
