use super::*;
use std::f64::consts::{PI, TAU};

const MODELS: [ReflectionModel; 2] = [ReflectionModel::Phong, ReflectionModel::Blinn];

fn material(brdf: Brdf, kd: f32, ks: f32, alpha: f32) -> Material {
    let mut m = Material::local(Rgb::ZERO, Rgb::splat(kd), Rgb::splat(ks), alpha);
    m.brdf = brdf;
    m
}

fn dir(theta: f64, phi: f64) -> Vec3A {
    Vec3A::new(
        (theta.sin() * phi.cos()) as f32,
        (theta.sin() * phi.sin()) as f32,
        theta.cos() as f32,
    )
}

/// `∫ g dω` over the hemisphere about +z for a `g` symmetric about +z: `2π ∫ g d(cos θ)` by
/// the midpoint rule, the azimuth stepping by the golden angle so every code path's φ varies.
fn hemisphere_1d(n: usize, mut g: impl FnMut(Vec3A) -> f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..n {
        let c = (i as f64 + 0.5) / n as f64;
        let phi = (i as f64 * 2.399_963_229_728_653) % TAU;
        sum += g(dir(c.acos(), phi));
    }
    TAU * sum / n as f64
}

/// `∫ g dω` over the whole sphere, midpoint rule in (cos θ, φ).
fn sphere_2d(n: usize, mut g: impl FnMut(Vec3A) -> f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..n {
        let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
        for j in 0..2 * n {
            let phi = TAU * (j as f64 + 0.5) / (2 * n) as f64;
            sum += g(dir(c.acos(), phi));
        }
    }
    sum * 4.0 * PI / (2 * n * n) as f64
}

/// The expected sample weight and the probability a sample is accepted, each lobe's
/// directions from a stratified grid of `(u1, u2)` and the lobes mixed by their exact choice
/// probabilities (a grid in `u0` would only approximate them).
fn mean_weight(lobes: &Lobes<'_>, n: Vec3A, v: Vec3A, grid: usize) -> (Rgb, f64) {
    let p_d = lobes.p_diffuse;
    let mut sum = Rgb::ZERO;
    let mut accepted = 0.0f64;
    for (u0, p) in [(0.5 * p_d, p_d), (0.5 * (1.0 + p_d), 1.0 - p_d)] {
        if p <= 0.0 {
            continue;
        }
        let mut lobe_sum = Rgb::ZERO;
        let mut lobe_accepted = 0usize;
        for i in 0..grid {
            for j in 0..grid {
                let u = [
                    u0,
                    (i as f32 + 0.5) / grid as f32,
                    (j as f32 + 0.5) / grid as f32,
                ];
                if let Some(s) = lobes.sample(n, v, u) {
                    lobe_sum += s.weight;
                    lobe_accepted += 1;
                }
            }
        }
        let cells = (grid * grid) as f32;
        sum += lobe_sum * (p / cells);
        accepted += f64::from(p) * lobe_accepted as f64 / f64::from(cells);
    }
    (sum, accepted)
}

#[test]
fn specular_albedos_at_normal_incidence_match_their_closed_forms() {
    let n = Vec3A::Z;
    for brdf in Brdf::ALL {
        for model in MODELS {
            for alpha in [1.0f32, 10.0, 100.0] {
                let m = material(brdf, 0.0, 1.0, alpha);
                let lobes = Lobes::new(&m, m.diffuse, model);
                let got = hemisphere_1d(200_000, |l| f64::from(lobes.f_cos(n, l, n).x));
                let want = f64::from(specular_albedo(brdf, model, &m));
                assert!(
                    (got - want).abs() < 2e-4 * want.max(1.0),
                    "{brdf:?} {model:?} α = {alpha}: ∫f·cos = {got}, closed form {want}"
                );
            }
        }
    }
    // The closed forms themselves at a few values worked by hand.
    let m = material(Brdf::Lecture, 0.0, 1.0, 9.0);
    assert!((specular_albedo(Brdf::Lecture, ReflectionModel::Phong, &m) - 0.2).abs() < 1e-7);
    assert_eq!(
        specular_albedo(Brdf::Physical, ReflectionModel::Phong, &m),
        1.0
    );
    // β = 0: the normalised Blinn lobe is the constant 1/π, albedo exactly 1; β = 2: the
    // lecture Blinn lobe gives 8/4·(1 − 1/4) = 1.5.
    let mut flat = m;
    flat.blinn_exponent = 0.0;
    let b0 = specular_albedo(Brdf::Physical, ReflectionModel::Blinn, &flat);
    assert!((b0 - 1.0).abs() < 1e-6, "{b0}");
    flat.blinn_exponent = 2.0;
    let b2 = specular_albedo(Brdf::Lecture, ReflectionModel::Blinn, &flat);
    assert!((b2 - 2.0 * 0.75).abs() < 1e-6, "8/4·(1 − 1/4) = {b2}");
}

#[test]
fn diffuse_albedo_is_kd_and_albedo_adds_the_lobes() {
    let n = Vec3A::Z;
    let m = material(Brdf::Lecture, 0.6, 0.0, 1.0);
    let lobes = Lobes::new(&m, m.diffuse, ReflectionModel::Phong);
    let got = hemisphere_1d(100_000, |l| f64::from(lobes.f_cos(n, l, n).y));
    assert!((got - 0.6).abs() < 1e-5, "{got}");
    let both = material(Brdf::Lecture, 0.5, 0.3, 5.0);
    let a = albedo(ReflectionModel::Phong, &both);
    assert!((a - Rgb::splat(0.5 + 0.3 * 2.0 / 6.0)).abs().max_element() < 1e-6);
    let mut glass = both;
    glass.reflect = Rgb::new(0.2, 0.5, 0.9);
    glass.transmit = Rgb::splat(0.4);
    let bound = reflectance_bound(ReflectionModel::Phong, &glass);
    assert!((bound - Rgb::new(1.2, 1.5, 1.9)).abs().max_element() < 1e-6);
    glass.fresnel = true;
    let bound = reflectance_bound(ReflectionModel::Phong, &glass);
    assert!((bound - Rgb::new(1.0, 1.1, 1.5)).abs().max_element() < 1e-6);
}

/// Every sample's weight is the chosen lobe's `f·cos` over its density times the probability
/// of choosing it.
#[test]
fn sample_weights_equal_f_cos_over_pdf() {
    let n = Vec3A::new(0.2, -0.3, 0.9).normalize();
    let v = Vec3A::new(-0.5, 0.4, 0.6).normalize();
    for brdf in Brdf::ALL {
        for model in MODELS {
            let m = material(brdf, 0.4, 0.5, 12.0);
            let lobes = Lobes::new(&m, m.diffuse, model);
            let p_d = lobes.p_diffuse;
            assert!(p_d > 0.0 && p_d < 1.0);
            let mut checked = 0;
            for i in 0..40 {
                for j in 0..40 {
                    for u0 in [0.5 * p_d, 0.5 * (1.0 + p_d)] {
                        let u = [u0, (i as f32 + 0.5) / 40.0, (j as f32 + 0.5) / 40.0];
                        let Some(s) = lobes.sample(n, v, u) else {
                            continue;
                        };
                        assert!((s.dir.length() - 1.0).abs() < 1e-5);
                        assert!(s.dir.dot(n) > 0.0, "only directions above the surface");
                        let want = if u0 < p_d {
                            lobes.diffuse_f_cos(n, s.dir) * FRAC_1_PI
                                / (p_d * warp::cosine_hemisphere_pdf(s.dir.dot(n)))
                        } else {
                            lobes.specular_f_cos(n, s.dir, v) * FRAC_1_PI
                                / ((1.0 - p_d) * lobes.specular_pdf(n, s.dir, v))
                        };
                        let rel =
                            ((s.weight - want).abs() / want.max(Rgb::splat(1e-6))).max_element();
                        // f32 powers of cosines near 1 cost a few ulps per exponent step.
                        assert!(
                            rel < 2e-3,
                            "{brdf:?} {model:?} u = {u:?}: {} vs {want}",
                            s.weight
                        );
                        checked += 1;
                    }
                }
            }
            assert!(
                checked > 2000,
                "{brdf:?} {model:?}: {checked} samples checked"
            );
        }
    }
}

#[test]
fn lecture_sample_weights_are_the_bounded_constants() {
    let n = Vec3A::Z;
    let v = Vec3A::new(0.3, 0.0, 0.954_0).normalize();
    let m = material(Brdf::Lecture, 0.0, 0.5, 20.0);
    let phong = Lobes::new(&m, m.diffuse, ReflectionModel::Phong);
    let blinn = Lobes::new(&m, m.diffuse, ReflectionModel::Blinn);
    for i in 0..30 {
        let u = [0.5, (i as f32 + 0.5) / 30.0, 0.37];
        if let Some(s) = phong.sample(n, v, u) {
            assert!(
                (s.weight - Rgb::splat(2.0 * 0.5 / 21.0))
                    .abs()
                    .max_element()
                    < 1e-7
            );
        }
        if let Some(s) = blinn.sample(n, v, u) {
            let h = (s.dir + v).normalize();
            let want = 8.0 * 0.5 * v.dot(h) / 81.0;
            assert!((s.weight.x - want).abs() < 1e-6, "{} vs {want}", s.weight.x);
        }
    }
}

/// The mixture density integrates to the fraction of samples that are not rejected: 1 at
/// normal incidence (every lobe above the horizon), less where part of a lobe falls below.
#[test]
fn pdf_integrates_to_the_accepted_fraction() {
    let n = Vec3A::Z;
    for (v, grazing) in [(Vec3A::Z, false), (dir(1.2, 0.7), true)] {
        for brdf in Brdf::ALL {
            for model in MODELS {
                let m = material(brdf, 0.3, 0.6, 4.0);
                let lobes = Lobes::new(&m, m.diffuse, model);
                let integral = sphere_2d(500, |l| f64::from(lobes.pdf(n, l, v)));
                let (_, accepted) = mean_weight(&lobes, n, v, 128);
                assert!(
                    (integral - accepted).abs() < 3e-3,
                    "{brdf:?} {model:?} v = {v}: ∫pdf = {integral}, accepted {accepted}"
                );
                if !grazing {
                    assert!((integral - 1.0).abs() < 3e-3, "{integral}");
                } else {
                    assert!(integral < 0.99, "part of the lobe is below: {integral}");
                }
            }
        }
    }
}

/// The sampling estimator's mean (weights over a stratified grid) equals the albedo by
/// quadrature, from an oblique direction too: the sampling is unbiased.
#[test]
fn sampled_albedo_matches_quadrature() {
    let n = Vec3A::Z;
    let v = dir(0.9, 2.0);
    for brdf in Brdf::ALL {
        for model in MODELS {
            let m = material(brdf, 0.3, 0.6, 6.0);
            let lobes = Lobes::new(&m, m.diffuse, model);
            let quad = sphere_2d(700, |l| f64::from(lobes.f_cos(n, l, v).x));
            let (mean, _) = mean_weight(&lobes, n, v, 200);
            let got = f64::from(mean.x);
            assert!(
                (got - quad).abs() < 5e-3 * quad,
                "{brdf:?} {model:?}: sampled {got}, quadrature {quad}"
            );
        }
    }
}

#[test]
fn the_physical_brdf_is_reciprocal_and_conserves_energy() {
    let n = Vec3A::Z;
    let m = material(Brdf::Physical, 0.3, 0.7, 30.0);
    for model in MODELS {
        let lobes = Lobes::new(&m, m.diffuse, model);
        for (a, b) in [
            (dir(0.3, 0.1), dir(0.8, 3.0)),
            (dir(1.1, 1.0), dir(1.2, 4.0)),
        ] {
            let f_ab = lobes.f_cos(n, a, b).x / a.z;
            let f_ba = lobes.f_cos(n, b, a).x / b.z;
            assert!((f_ab - f_ba).abs() < 1e-5 * f_ab.max(1.0), "{model:?}");
        }
    }
    // Modified Phong with kd + ks = 1: the albedo never exceeds 1 from any direction.
    let lobes = Lobes::new(&m, m.diffuse, ReflectionModel::Phong);
    for theta in [0.0, 0.5, 1.0, 1.4, 1.55] {
        let v = dir(theta, 0.3);
        let a = sphere_2d(500, |l| f64::from(lobes.f_cos(n, l, v).x));
        assert!(a <= 1.0 + 2e-3, "θv = {theta}: albedo {a}");
    }
}

#[test]
fn nothing_is_sampled_from_below_or_from_black_lobes() {
    let n = Vec3A::Z;
    let m = material(Brdf::Lecture, 0.5, 0.5, 10.0);
    let lobes = Lobes::new(&m, m.diffuse, ReflectionModel::Phong);
    assert_eq!(lobes.sample(n, -Vec3A::Z, [0.2, 0.5, 0.5]), None);
    assert_eq!(lobes.pdf(n, Vec3A::Z, -Vec3A::Z), 0.0);
    let black = material(Brdf::Lecture, 0.0, 0.0, 10.0);
    let lobes = Lobes::new(&black, black.diffuse, ReflectionModel::Blinn);
    assert!(lobes.is_black());
    assert_eq!(lobes.weight(), 0.0);
    assert_eq!(lobes.sample(n, Vec3A::Z, [0.2, 0.5, 0.5]), None);
}

#[test]
fn brdf_names_round_trip() {
    for b in Brdf::ALL {
        assert_eq!(Brdf::from_name(b.name()), Some(b));
    }
    assert_eq!(Brdf::from_name("Lecture"), None);
}
