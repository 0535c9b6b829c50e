//! A smooth conductor: polished metal (Mitsuba's `conductor`).
//!
//! Light arriving from `wi` leaves only in the mirror direction `(-wi.x, -wi.y, wi.z)`,
//! scaled by the conductor's Fresnel reflectance `F(cos θ_i)` for its complex index of
//! refraction `η + ik` (relative to the outside, per RGB channel; see
//! [`super::fresnel::fresnel_conductor`]) and by `specular_reflectance`. The BSDF is a
//! Dirac delta: [`super::Material::eval`] and [`super::Material::pdf`] are 0 everywhere and
//! only [`Conductor::sample`] finds the reflection (weight `F · specular_reflectance`).
//! One-sided: nothing is reflected from below the surface.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `eta` | 0 | real part `η` of the complex index of refraction, linear RGB, each channel finite and `>= 0` |
//! | `k` | 1 | imaginary part `k` (absorption), linear RGB, each channel finite and `>= 0` |
//! | `specular_reflectance` | 1 (white) | linear RGB scale of the reflection, each channel finite and `>= 0` (1 for physical realism) |
//! | `fresnel` | `Exact` | [`FresnelModel::Exact`], or [`FresnelModel::Schlick`] with the exact `F0` |
//!
//! The default `η = 0, k = 1` is Mitsuba's `material = "none"`: it reflects everything at
//! every angle, an ideal mirror, so a scene's `conductor` with material `none` is simply a
//! [`super::Mirror`] (which is what loaders should make of it).
//!
//! Named materials: [`metal`] gives `(η, k)` for every name of [`METAL_NAMES`], the names
//! Mitsuba 3's `conductor` accepts for its `material` parameter (`"Au"`, `"Ag"`, `"Cu"`,
//! `"Al"`, `"Cr"`, `"W"`, `"Ni_palik"`, …; there is no `Ni`, `Ti` or `Pt` in Mitsuba 3.9.1).
//! The numbers are Mitsuba's: its tabulated spectral η and k (from Palik's *Handbook of
//! Optical Constants of Solids* and other measurements) reduced to linear sRGB by its
//! `scalar_rgb` variant, read from Mitsuba 3.9.1 with
//! `mi.traverse(mi.load_dict({"type": "conductor", "material": name}))` (see
//! `crates/scene/tests/data/gen_mitsuba_bsdf.py`, which also writes them into the test data
//! that checks this table). Where Mitsuba clamps an out-of-gamut colour, the clamped values
//! are given (AlSb's red η and k are 0, for example).

use super::fresnel::FresnelModel;
use super::BsdfSample;
use luxel_math::{Rgb, Vector3};

/// A smooth conductor. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conductor {
    /// Real part of the complex index of refraction.
    pub eta: Rgb,
    /// Imaginary part of the complex index of refraction (absorption).
    pub k: Rgb,
    /// Scale of the reflected light.
    pub specular_reflectance: Rgb,
    /// Exact Fresnel equations or Schlick's approximation.
    pub fresnel: FresnelModel,
}

impl Default for Conductor {
    fn default() -> Self {
        Self {
            eta: Rgb::BLACK,
            k: Rgb::WHITE,
            specular_reflectance: Rgb::WHITE,
            fresnel: FresnelModel::Exact,
        }
    }
}

impl Conductor {
    /// The conductor of a named material ([`metal`]), `None` for an unknown name.
    #[must_use]
    pub fn named(name: &str) -> Option<Self> {
        let (eta, k) = metal(name)?;
        Some(Self {
            eta,
            k,
            ..Self::default()
        })
    }

    pub(crate) fn check(&self) -> Result<(), String> {
        check_complex_ior("conductor", self.eta, self.k)?;
        super::check_colour("conductor specular_reflectance", self.specular_reflectance)
    }

    /// The mirror direction of `wi` with weight `F(cos θ_i) · specular_reflectance`.
    #[must_use]
    pub fn sample(&self, wi: Vector3) -> Option<BsdfSample> {
        if !(wi.z > 0.0 && wi.is_finite()) {
            return None;
        }
        let f = self.fresnel.conductor(wi.z, self.eta, self.k);
        Some(BsdfSample {
            wo: Vector3::new(-wi.x, -wi.y, wi.z),
            weight: f * self.specular_reflectance,
            pdf: 0.0,
            delta: true,
            eta: 1.0,
        })
    }
}

/// `eta` and `k` finite and non-negative, for the conductor materials.
pub(crate) fn check_complex_ior(what: &str, eta: Rgb, k: Rgb) -> Result<(), String> {
    super::check_colour(&format!("{what} eta"), eta)?;
    super::check_colour(&format!("{what} k"), k)
}

/// The complex index of refraction `(η, k)` of a material Mitsuba 3 names (see
/// [`METAL_NAMES`] and the [module documentation](self)), or `None` for an unknown name.
/// Names are case-sensitive, as in Mitsuba.
#[must_use]
pub fn metal(name: &str) -> Option<(Rgb, Rgb)> {
    METALS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, eta, k)| (Rgb::from(eta), Rgb::from(k)))
}

/// Every name [`metal`] knows, in the order of Mitsuba's files (sorted by byte value).
pub const METAL_NAMES: &[&str] = &{
    let mut names = [""; METALS.len()];
    let mut i = 0;
    while i < METALS.len() {
        names[i] = METALS[i].0;
        i += 1;
    }
    names
};

/// `(name, η, k)` as Mitsuba 3.9.1's `scalar_rgb` variant has them.
const METALS: [(&str, [f32; 3], [f32; 3]); 71] = [
    (
        "Ag",
        [0.1552762, 0.116727956, 0.13838764],
        [4.8283544, 3.1222224, 2.1469011],
    ),
    (
        "Al",
        [1.6575009, 0.8804047, 0.52124447],
        [9.223811, 6.269502, 4.837004],
    ),
    (
        "AlAs",
        [3.605296, 3.2329378, 2.2163186],
        [0.0006794373, 0.0, 0.007512709],
    ),
    (
        "AlAs_palik",
        [3.605296, 3.2329378, 2.2163186],
        [0.0006794373, 0.0, 0.007512709],
    ),
    (
        "AlSb",
        [0.0, 4.1393747, 4.6692543],
        [0.0, 0.09400908, 1.30057],
    ),
    (
        "AlSb_palik",
        [0.0, 4.1393747, 4.6692543],
        [0.0, 0.09400908, 1.30057],
    ),
    (
        "Au",
        [0.14303598, 0.37530708, 1.4420453],
        [3.982997, 2.3855565, 1.6033592],
    ),
    (
        "Be",
        [4.1850123, 3.1850293, 2.7840612],
        [3.835466, 3.0101223, 2.868994],
    ),
    (
        "Be_palik",
        [4.1850123, 3.1850293, 2.7840612],
        [3.835466, 3.0101223, 2.868994],
    ),
    (
        "Cr",
        [4.3696675, 2.9165053, 1.6549046],
        [5.206547, 4.231306, 3.7546988],
    ),
    ("CsI", [2.1448996, 1.7023189, 1.6624272], [0.0, 0.0, 0.0]),
    (
        "CsI_palik",
        [2.1448996, 1.7023189, 1.6624272],
        [0.0, 0.0, 0.0],
    ),
    (
        "Cu",
        [0.20100547, 0.9237495, 1.1022154],
        [3.9132621, 2.4530451, 2.1420898],
    ),
    (
        "Cu2O",
        [3.5517726, 2.9498696, 2.7518754],
        [0.11420702, 0.19389686, 0.6061339],
    ),
    (
        "Cu2O_palik",
        [3.5517726, 2.9498696, 2.7518754],
        [0.11420702, 0.19389686, 0.6061339],
    ),
    (
        "CuO",
        [3.247541, 2.4478052, 2.2102196],
        [0.52108955, 0.57003075, 0.72217894],
    ),
    (
        "CuO_palik",
        [3.247541, 2.4478052, 2.2102196],
        [0.52108955, 0.57003075, 0.72217894],
    ),
    (
        "Cu_palik",
        [0.21322851, 0.9197154, 1.1024108],
        [3.9218733, 2.4573317, 2.136584],
    ),
    (
        "Hg",
        [2.3989387, 1.440028, 0.9095704],
        [6.327587, 4.371925, 3.4217637],
    ),
    (
        "HgTe",
        [4.77904, 3.2311962, 2.6599011],
        [1.6316127, 1.5808104, 1.7292874],
    ),
    (
        "HgTe_palik",
        [4.77904, 3.2311962, 2.6599011],
        [1.6316127, 1.5808104, 1.7292874],
    ),
    (
        "Hg_palik",
        [2.3989387, 1.440028, 0.9095704],
        [6.327587, 4.371925, 3.4217637],
    ),
    (
        "Ir",
        [3.0863, 2.0821905, 1.6179146],
        [5.592153, 4.067088, 3.267312],
    ),
    (
        "Ir_palik",
        [3.0863, 2.0821905, 1.6179146],
        [5.592153, 4.067088, 3.267312],
    ),
    (
        "K",
        [0.06404319, 0.046409767, 0.038184915],
        [2.1041996, 1.34894, 0.9131259],
    ),
    (
        "K_palik",
        [0.06404319, 0.046409767, 0.038184915],
        [2.1041996, 1.34894, 0.9131259],
    ),
    (
        "Li",
        [0.26579094, 0.19561832, 0.22094862],
        [3.540155, 2.3111234, 1.6686072],
    ),
    (
        "Li_palik",
        [0.26579094, 0.19561832, 0.22094862],
        [3.540155, 2.3111234, 1.6686072],
    ),
    (
        "MgO",
        [2.0895839, 1.6507235, 1.594879],
        [4.3326952e-12, 0.0, 2.4986457e-11],
    ),
    (
        "MgO_palik",
        [2.0895839, 1.6507235, 1.594879],
        [4.3326952e-12, 0.0, 2.4986457e-11],
    ),
    (
        "Mo",
        [4.483974, 3.5251307, 2.7763104],
        [4.1114373, 3.420827, 3.1506073],
    ),
    (
        "Mo_palik",
        [4.483974, 3.5251307, 2.7763104],
        [4.1114373, 3.420827, 3.1506073],
    ),
    (
        "Na_palik",
        [0.060269356, 0.056140948, 0.061988432],
        [3.1792734, 2.1124904, 1.5790411],
    ),
    (
        "Nb",
        [3.420074, 2.7900932, 2.3956294],
        [3.4413946, 2.7376661, 2.5797458],
    ),
    (
        "Nb_palik",
        [3.420074, 2.7900932, 2.3956294],
        [3.4413946, 2.7376661, 2.5797458],
    ),
    (
        "Ni_palik",
        [2.3673046, 1.6633731, 1.4670781],
        [4.4988117, 3.050153, 2.3454392],
    ),
    (
        "Rh",
        [2.5857935, 1.8602164, 1.5542634],
        [6.7822604, 4.702987, 3.976073],
    ),
    (
        "Rh_palik",
        [2.5857935, 1.8602164, 1.5542634],
        [6.7822604, 4.702987, 3.976073],
    ),
    (
        "Se",
        [4.0583115, 2.842935, 2.8208535],
        [0.75404954, 0.6384435, 0.52180755],
    ),
    (
        "Se-e",
        [5.722849, 4.165736, 4.0813384],
        [0.8711363, 1.1051575, 1.5653203],
    ),
    (
        "Se-e_palik",
        [5.722849, 4.165736, 4.0813384],
        [0.8711363, 1.1051575, 1.5653203],
    ),
    (
        "Se_palik",
        [4.0583115, 2.842935, 2.8208535],
        [0.75404954, 0.6384435, 0.52180755],
    ),
    (
        "SiC",
        [3.1723416, 2.5259717, 2.4793706],
        [7.5376636e-07, 0.0, 1.0192531e-05],
    ),
    (
        "SiC_palik",
        [3.1723416, 2.5259717, 2.4793706],
        [7.5376636e-07, 0.0, 1.0192531e-05],
    ),
    ("SnTe", [4.5242496, 1.981645, 1.2815913], [0.0, 0.0, 0.0]),
    (
        "SnTe_palik",
        [4.5242496, 1.981645, 1.2815913],
        [0.0, 0.0, 0.0],
    ),
    (
        "Ta",
        [2.062721, 2.3929389, 2.6279287],
        [2.4083598, 1.7414864, 1.9470278],
    ),
    (
        "Ta_palik",
        [2.062721, 2.3929389, 2.6279287],
        [2.4083598, 1.7414864, 1.9470278],
    ),
    (
        "Te",
        [7.3902335, 4.482105, 2.637106],
        [3.2560222, 3.5270588, 3.2920542],
    ),
    (
        "Te-e",
        [7.508907, 4.2964287, 2.3699877],
        [5.5839286, 4.947205, 3.9975922],
    ),
    (
        "Te-e_palik",
        [7.508907, 4.2964287, 2.3699877],
        [5.5839286, 4.947205, 3.9975922],
    ),
    (
        "Te_palik",
        [7.3902335, 4.482105, 2.637106],
        [3.2560222, 3.5270588, 3.2920542],
    ),
    ("ThF4", [1.8307136, 1.4422286, 1.3876476], [0.0, 0.0, 0.0]),
    (
        "ThF4_palik",
        [1.8307136, 1.4422286, 1.3876476],
        [0.0, 0.0, 0.0],
    ),
    (
        "TiC",
        [3.7005284, 2.8374221, 2.582287],
        [3.265635, 2.3515892, 2.1727905],
    ),
    (
        "TiC_palik",
        [3.7005284, 2.8374221, 2.582287],
        [3.265635, 2.3515892, 2.1727905],
    ),
    (
        "TiN",
        [1.6484497, 1.150516, 1.3798234],
        [3.368328, 1.9434981, 1.1020677],
    ),
    (
        "TiN_palik",
        [1.6484497, 1.150516, 1.3798234],
        [3.368328, 1.9434981, 1.1020677],
    ),
    (
        "TiO2",
        [3.45661, 2.8017359, 2.905175],
        [0.00010526484, 0.0, 0.0006528865],
    ),
    (
        "TiO2-e",
        [3.1065645, 2.5131683, 2.5824444],
        [2.9751605e-05, 0.0, 0.00018269809],
    ),
    (
        "TiO2-e_palik",
        [3.1065645, 2.5131683, 2.5824444],
        [2.9751605e-05, 0.0, 0.00018269809],
    ),
    (
        "TiO2_palik",
        [3.45661, 2.8017359, 2.905175],
        [0.00010526484, 0.0, 0.0006528865],
    ),
    (
        "VC",
        [3.657566, 2.752736, 2.532672],
        [3.0683007, 2.1986873, 1.9631927],
    ),
    (
        "VC_palik",
        [3.657566, 2.752736, 2.532672],
        [3.0683007, 2.1986873, 1.9631927],
    ),
    (
        "VN",
        [2.8656023, 2.119189, 1.9400911],
        [3.0322425, 2.0561156, 1.6163063],
    ),
    (
        "VN_palik",
        [2.8656023, 2.119189, 1.9400911],
        [3.0322425, 2.0561156, 1.6163063],
    ),
    (
        "V_palik",
        [4.277582, 3.5129488, 2.7610714],
        [3.4913008, 2.8894548, 3.111522],
    ),
    (
        "W",
        [4.3708167, 3.3002465, 2.9984074],
        [3.5006406, 2.604874, 2.2732332],
    ),
    (
        "a-C",
        [2.9440458, 2.2271364, 1.9681617],
        [0.8874649, 0.7992985, 0.81529],
    ),
    ("d-C", [2.7087197, 2.3188257, 2.2288976], [0.0, 0.0, 0.0]),
    (
        "d-C_palik",
        [2.7087197, 2.3188257, 2.2288976],
        [0.0, 0.0, 0.0],
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_metals_are_found_and_listed() {
        assert!(METAL_NAMES.len() >= 9);
        for name in ["Au", "Ag", "Cu", "Al", "Cr", "W", "Ni_palik"] {
            assert!(METAL_NAMES.contains(&name), "{name}");
            let (eta, k) = metal(name).unwrap();
            // Metals absorb: k well above 1 in every channel.
            assert!(k.r > 1.0 && k.g > 1.0 && k.b > 1.0, "{name}: {k:?}");
            assert!(eta.is_finite());
        }
        assert!(metal("au").is_none() && metal("none").is_none() && metal("").is_none());
        for pair in METAL_NAMES.windows(2) {
            assert!(pair[0] < pair[1], "sorted and unique: {pair:?}");
        }
        // Gold reflects red more than blue at normal incidence.
        let gold = Conductor::named("Au").unwrap();
        let f = gold.sample(Vector3::Z).unwrap().weight;
        assert!(f.r > 0.9 && f.b < 0.7, "{f:?}");
    }

    #[test]
    fn the_default_is_an_ideal_mirror() {
        let c = Conductor::default();
        for cos in [1.0f32, 0.5, 0.01] {
            let wi = Vector3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let s = c.sample(wi).unwrap();
            assert!(s.delta && s.pdf == 0.0);
            assert_eq!(s.wo, Vector3::new(-wi.x, -wi.y, wi.z));
            for w in s.weight.to_array() {
                assert!((w - 1.0).abs() < 1e-6);
            }
        }
        assert!(c.sample(Vector3::new(0.0, 0.0, -1.0)).is_none());
        assert!(c.sample(Vector3::new(f32::NAN, 0.0, 1.0)).is_none());
    }

    #[test]
    fn check_refuses_negative_or_non_finite_indices() {
        assert!(Conductor::default().check().is_ok());
        for name in METAL_NAMES {
            assert!(Conductor::named(name).unwrap().check().is_ok(), "{name}");
        }
        let bad = Conductor {
            k: Rgb::new(1.0, -1.0, 1.0),
            ..Conductor::default()
        };
        assert!(bad.check().unwrap_err().contains("conductor k"));
        let bad = Conductor {
            eta: Rgb::new(f32::NAN, 1.0, 1.0),
            ..Conductor::default()
        };
        assert!(bad.check().unwrap_err().contains("conductor eta"));
    }
}
