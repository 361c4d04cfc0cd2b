<!-- Mirror sphere on a diffuse floor for scripts/compare-mitsuba: the Mitsuba 3 form of
     mirror.toml (same coordinates). Parameters: spp, width, height, max_depth (illum's D is
     D + 2 here: Mitsuba counts path vertices), rr_depth (4 = illum's roulette after 3 bounces). -->
<scene version="3.0.0">
    <default name="spp" value="512"/>
    <default name="width" value="320"/>
    <default name="height" value="240"/>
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
            <lookat origin="0, 1.8, 5.5" target="0, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- illum Ld = 8, attenuation [0, 0, 1]: intensity π·8 -->
    <emitter type="point">
        <point name="position" x="2.5" y="4" z="3"/>
        <rgb name="intensity" value="25.132741228718345"/>
    </emitter>

    <shape type="rectangle">   <!-- floor: x, z in [-3, 3], y = 0 -->
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">   <!-- back wall: x in [-3, 3], y in [0, 3], z = -3 -->
        <transform name="to_world">
            <scale x="3" y="1.5"/><translate y="1.5" z="-3"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.3, 0.6"/></bsdf>
        </bsdf>
    </shape>

    <!-- perfect mirror: no complex index (material "none"), reflectance 0.9 -->
    <shape type="sphere">
        <point name="center" x="-0.5" y="1" z="-0.3"/>
        <float name="radius" value="1"/>
        <bsdf type="conductor">
            <string name="material" value="none"/>
            <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="1.3" y="0.5" z="0.6"/>
        <float name="radius" value="0.5"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.4, 0.1"/></bsdf>
        </bsdf>
    </shape>
</scene>
