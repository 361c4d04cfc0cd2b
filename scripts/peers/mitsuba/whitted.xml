<!-- The Whitted peer scene's geometry for Mitsuba 3: the form of whitted.toml used by
     scripts/compare-mitsuba (as the fourth scene) and by scripts/bench-peers (path-tracing
     throughput). Same coordinates as illum's scene. Parameters: spp, width, height, max_depth
     (illum's D is D + 2 here: Mitsuba counts path vertices), rr_depth (4 = Russian roulette from
     the vertex where illum starts it, after 3 bounces). -->
<scene version="3.0.0">
    <default name="spp" value="512"/>
    <default name="width" value="320"/>
    <default name="height" value="240"/>
    <default name="max_depth" value="7"/>
    <default name="rr_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <sensor type="perspective">
        <!-- illum's fov_y 42.65386° is 55° across at 4:3; Mitsuba takes the vertical angle too -->
        <float name="fov" value="42.65386164397123"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, -6" target="0, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- illum Ld = 48, attenuation [0, 0, 1]: intensity π·48 -->
    <emitter type="point">
        <point name="position" x="4" y="8" z="-6"/>
        <rgb name="intensity" value="150.79644737231007"/>
    </emitter>
    <!-- illum's background -->
    <emitter type="constant">
        <rgb name="radiance" value="0.35, 0.55, 0.85"/>
    </emitter>

    <!-- Floor: illum's plane y = 0 as a 20000 × 20000 rectangle. The rectangle's u runs along
         +x and its v along -z after the rotation; to_uv makes one check per world unit (the
         texture has two per uv unit), and color0 falls where floor(x) + floor(z) is odd, which
         is illum's color_b. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="10000"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.9, 0.1, 0.1"/>
                    <rgb name="color1" value="0.95, 0.9, 0.1"/>
                    <transform name="to_uv"><scale x="10000" y="10000"/></transform>
                </texture>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- perfect mirror, reflectance 0.9 -->
        <point name="center" x="1.6" y="1" z="0.8"/>
        <float name="radius" value="1"/>
        <bsdf type="conductor">
            <string name="material" value="none"/>
            <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- glass, exact Fresnel, ior 1.5 -->
        <point name="center" x="-0.55" y="0.9" z="-0.9"/>
        <float name="radius" value="0.9"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
            <float name="ext_ior" value="1"/>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- Lambertian blue -->
        <point name="center" x="-2" y="0.75" z="1.2"/>
        <float name="radius" value="0.75"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.35, 0.9"/></bsdf>
        </bsdf>
    </shape>
</scene>
