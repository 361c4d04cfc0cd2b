<!-- Depth of field for scripts/compare-mitsuba: the Mitsuba 3 form of dof.toml (same
     coordinates). Parameters: spp, width, height, max_depth (illum's D is D + 2 here: Mitsuba
     counts path vertices), rr_depth (4 = illum's roulette after 3 bounces). -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="192"/>
    <default name="height" value="144"/>
    <default name="max_depth" value="6"/>
    <default name="rr_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <!-- illum's thin lens: aperture_radius and focus_distance mean the same here -->
    <sensor type="thinlens">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="y"/>
        <float name="aperture_radius" value="0.25"/>
        <float name="focus_distance" value="5.544366510251645"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, 5.5" target="0, 0.5, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.3, 0.4, 0.6"/>
    </emitter>
    <!-- illum Ld = 8, attenuation [0, 0, 1]: intensity π·8 -->
    <emitter type="point">
        <point name="position" x="-3" y="5" z="4"/>
        <rgb name="intensity" value="25.132741228718345"/>
    </emitter>

    <!-- Floor: x, z in [-10, 10] at y = 0. u runs along +x and v along -z after the rotation;
         to_uv makes one check per world unit (the texture has two per uv unit), and color0
         falls where floor(x) + floor(z) is odd (the offsets of -10 are even), illum's color_b. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="10"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.15, 0.15, 0.15"/>
                    <rgb name="color1" value="0.8, 0.8, 0.8"/>
                    <transform name="to_uv"><scale x="10" y="10"/></transform>
                </texture>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- near, out of focus -->
        <point name="center" x="-1.1" y="0.4" z="2.2"/>
        <float name="radius" value="0.4"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.15, 0.1"/></bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- in focus -->
        <point name="center" x="0" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.15, 0.7, 0.2"/></bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">   <!-- far, out of focus -->
        <point name="center" x="1.3" y="0.6" z="-3"/>
        <float name="radius" value="0.6"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.25, 0.8"/></bsdf>
        </bsdf>
    </shape>
</scene>
