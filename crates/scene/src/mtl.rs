//! MTL materials onto illum's model (Wavefront's MTL `illum` models 0–10): every mapping is
//! documented in README "Meshes".

use crate::obj::ObjMaterial;
use illum_math::Rgb;
use illum_shading::Material;

/// MTL's defaults where a file is silent: `Kd` 0.8 grey (the MTL specification's default
/// diffuse), no ambient, no specular.
pub fn default_material() -> Material {
    Material::local(Rgb::ZERO, Rgb::splat(0.8), Rgb::ZERO, 1.0)
}

/// The illum material for an MTL material.
///
/// - `Ka` → ambient, `Kd` → diffuse, `Ks` → specular, `Ns` → shininess (α), `Ni` → ior.
/// - `illum` 0: colour only — `Kd` becomes the ambient coefficient, no diffuse or specular;
///   1: ambient + diffuse (specular dropped); 2 (and absent): + the specular highlight;
///   3: + mirror reflection weighted by `Ks`; 5: the same with dielectric Fresnel (`Ni`);
///   4, 6: refraction with `Ni`, transmission from `Tf` (or `1 − d`), reflection by `Ks`;
///   7: the same with Fresnel; 8, 9, 10 (reflection/glass "without ray tracing", shadows on
///   invisible surfaces): the local model of 2, no secondary rays.
pub fn material(m: &ObjMaterial) -> Material {
    let d = default_material();
    let ka = m.ambient.unwrap_or(d.ambient);
    let kd = m.diffuse.unwrap_or(d.diffuse);
    let ks = m.specular.unwrap_or(d.specular);
    let shininess = m.shininess.unwrap_or(1.0).max(0.0);
    let mut out = Material::local(ka, kd, ks, shininess);
    out.ior = m.ior.filter(|n| *n > 0.0).unwrap_or(1.0);
    let transmission = m
        .transmission
        .unwrap_or_else(|| Rgb::splat(1.0 - m.dissolve.unwrap_or(1.0).clamp(0.0, 1.0)));
    match m.illum.unwrap_or(2) {
        0 => {
            out.ambient = kd;
            out.diffuse = Rgb::ZERO;
            out.specular = Rgb::ZERO;
        }
        1 => out.specular = Rgb::ZERO,
        3 => out.reflect = ks,
        5 => {
            out.reflect = ks;
            out.fresnel = true;
        }
        4 | 6 => {
            out.reflect = ks;
            out.transmit = transmission;
        }
        7 => {
            out.reflect = ks;
            out.transmit = transmission;
            out.fresnel = true;
        }
        _ => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mtl(illum: Option<u8>) -> ObjMaterial {
        ObjMaterial {
            name: "m".into(),
            ambient: Some(Rgb::splat(0.1)),
            diffuse: Some(Rgb::new(0.8, 0.2, 0.1)),
            specular: Some(Rgb::splat(0.5)),
            shininess: Some(64.0),
            ior: Some(1.5),
            dissolve: Some(0.25),
            transmission: None,
            illum,
        }
    }

    #[test]
    fn illum_models_map_to_effects() {
        let m = material(&mtl(Some(0)));
        assert_eq!(
            (m.ambient, m.diffuse, m.specular),
            (Rgb::new(0.8, 0.2, 0.1), Rgb::ZERO, Rgb::ZERO)
        );
        let m = material(&mtl(Some(1)));
        assert_eq!(m.specular, Rgb::ZERO);
        let m = material(&mtl(None));
        assert_eq!(
            (m.specular, m.shininess, m.reflect, m.transmit),
            (Rgb::splat(0.5), 64.0, Rgb::ZERO, Rgb::ZERO)
        );
        let m = material(&mtl(Some(3)));
        assert_eq!(
            (m.reflect, m.transmit, m.fresnel),
            (Rgb::splat(0.5), Rgb::ZERO, false)
        );
        let m = material(&mtl(Some(5)));
        assert!(m.fresnel && m.reflect == Rgb::splat(0.5));
        let m = material(&mtl(Some(4)));
        assert_eq!(
            (m.transmit, m.ior),
            (Rgb::splat(0.75), 1.5),
            "transmission 1 − d"
        );
        let mut glass = mtl(Some(7));
        glass.transmission = Some(Rgb::new(0.9, 1.0, 0.9));
        let m = material(&glass);
        assert_eq!(
            (m.transmit, m.fresnel),
            (Rgb::new(0.9, 1.0, 0.9), true),
            "Tf wins over d"
        );
        for illum in [8, 9, 10] {
            let m = material(&mtl(Some(illum)));
            assert_eq!(
                (m.reflect, m.transmit),
                (Rgb::ZERO, Rgb::ZERO),
                "illum {illum}: no ray tracing"
            );
        }
    }
}
