<!-- Glass sphere under a constant sky for scripts/compare-mitsuba: the Mitsuba 3 form of
     glass.toml (same coordinates). Parameters: spp, width, height, max_depth (illum's D is
     D + 2 here: Mitsuba counts path vertices), rr_depth (4 = illum's roulette after 3 bounces). -->
<scene version="3.0.0">
    <default name="spp" value="512"/>
    <default name="width" value="320"/>
    <default name="height" value="240"/>
    <default name="max_depth" value="10"/>
    <default name="rr_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 5" target="0, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- illum's background: the radiance of every escaping ray -->
    <emitter type="constant">
        <rgb name="radiance" value="0.5, 0.6, 0.8"/>
    </emitter>
    <!-- illum Ld = 6, attenuation [0, 0, 1]: intensity π·6 -->
    <emitter type="point">
        <point name="position" x="-3" y="5" z="2"/>
        <rgb name="intensity" value="18.84955592153876"/>
    </emitter>

    <shape type="rectangle">   <!-- floor: x, z in [-5, 5], y = 0 -->
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
        </bsdf>
    </shape>

    <!-- glass: exact Fresnel reflection and refraction, ior 1.5 inside, 1 outside -->
    <shape type="sphere">
        <point name="center" x="0" y="1.01" z="0"/>
        <float name="radius" value="1"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
            <float name="ext_ior" value="1"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="1.4" y="0.5" z="-1.8"/>
        <float name="radius" value="0.5"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.1, 0.1"/></bsdf>
        </bsdf>
    </shape>
</scene>
