//! Materials: the lecture's 24-entry table ("Example of Materials") exactly as
//! printed, name lookup with suggestions, and the push-constant layout each
//! draw receives its material in.

use glam::DVec3;

/// A material of the lecture's lighting formula. `shininess` is the specular
/// exponent itself (the table's shininess times 128).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    pub emission: DVec3,
    pub shininess: f64,
    /// The share of the colour seen along the mirror-reflected view ray
    /// (the lecture's "Advanced Shading"), 0..1.
    pub reflect: f64,
    /// The share seen along the refracted ray, through the solid, 0..1;
    /// `reflect + refract <= 1`.
    pub refract: f64,
    /// The index of refraction (the outside medium's is 1).
    pub ior: f64,
}

/// The default index of refraction (glass).
pub const DEFAULT_IOR: f64 = 1.5;

impl Default for Material {
    /// OpenGL's default material.
    fn default() -> Self {
        Self {
            ambient: DVec3::splat(0.2),
            diffuse: DVec3::splat(0.8),
            specular: DVec3::ZERO,
            emission: DVec3::ZERO,
            shininess: 0.0,
            reflect: 0.0,
            refract: 0.0,
            ior: DEFAULT_IOR,
        }
    }
}

/// One row of the lecture's table: name, ambient, diffuse, specular, and the
/// shininess as printed (a fraction of 128).
pub struct TableEntry {
    pub name: &'static str,
    pub ambient: [f64; 3],
    pub diffuse: [f64; 3],
    pub specular: [f64; 3],
    pub table_shininess: f64,
}

impl TableEntry {
    /// The exponent used: the table's shininess times 128 (emerald 0.6 -> 76.8).
    pub fn exponent(&self) -> f64 {
        self.table_shininess * 128.0
    }

    pub fn material(&self) -> Material {
        Material {
            ambient: DVec3::from(self.ambient),
            diffuse: DVec3::from(self.diffuse),
            specular: DVec3::from(self.specular),
            emission: DVec3::ZERO,
            shininess: self.exponent(),
            ..Material::default()
        }
    }
}

macro_rules! table {
    ($($name:literal $a:expr, $d:expr, $s:expr, $n:expr;)*) => {
        &[$(TableEntry { name: $name, ambient: $a, diffuse: $d, specular: $s, table_shininess: $n }),*]
    };
}

/// The lecture's "Example of Materials" table, in its order.
pub const TABLE: &[TableEntry] = table! {
    "emerald" [0.0215, 0.1745, 0.0215], [0.07568, 0.61424, 0.07568], [0.633, 0.727811, 0.633], 0.6;
    "jade" [0.135, 0.2225, 0.1575], [0.54, 0.89, 0.63], [0.316228, 0.316228, 0.316228], 0.1;
    "obsidian" [0.05375, 0.05, 0.06625], [0.18275, 0.17, 0.22525], [0.332741, 0.328634, 0.346435], 0.3;
    "pearl" [0.25, 0.20725, 0.20725], [1.0, 0.829, 0.829], [0.296648, 0.296648, 0.296648], 0.088;
    "ruby" [0.1745, 0.01175, 0.01175], [0.61424, 0.04136, 0.04136], [0.727811, 0.626959, 0.626959], 0.6;
    "turquoise" [0.1, 0.18725, 0.1745], [0.396, 0.74151, 0.69102], [0.297254, 0.30829, 0.306678], 0.1;
    "brass" [0.329412, 0.223529, 0.027451], [0.780392, 0.568627, 0.113725], [0.992157, 0.941176, 0.807843], 0.21794872;
    "bronze" [0.2125, 0.1275, 0.054], [0.714, 0.4284, 0.18144], [0.393548, 0.271906, 0.166721], 0.2;
    "chrome" [0.25, 0.25, 0.25], [0.4, 0.4, 0.4], [0.774597, 0.774597, 0.774597], 0.6;
    "copper" [0.19125, 0.0735, 0.0225], [0.7038, 0.27048, 0.0828], [0.256777, 0.137622, 0.086014], 0.1;
    "gold" [0.24725, 0.1995, 0.0745], [0.75164, 0.60648, 0.22648], [0.628281, 0.555802, 0.366065], 0.4;
    "silver" [0.19225, 0.19225, 0.19225], [0.50754, 0.50754, 0.50754], [0.508273, 0.508273, 0.508273], 0.4;
    "black plastic" [0.0, 0.0, 0.0], [0.01, 0.01, 0.01], [0.50, 0.50, 0.50], 0.25;
    "cyan plastic" [0.0, 0.1, 0.06], [0.0, 0.50980392, 0.50980392], [0.50196078, 0.50196078, 0.50196078], 0.25;
    "green plastic" [0.0, 0.0, 0.0], [0.1, 0.35, 0.1], [0.45, 0.55, 0.45], 0.25;
    "red plastic" [0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.7, 0.6, 0.6], 0.25;
    "white plastic" [0.0, 0.0, 0.0], [0.55, 0.55, 0.55], [0.70, 0.70, 0.70], 0.25;
    "yellow plastic" [0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.60, 0.60, 0.50], 0.25;
    "black rubber" [0.02, 0.02, 0.02], [0.01, 0.01, 0.01], [0.4, 0.4, 0.4], 0.078125;
    "cyan rubber" [0.0, 0.05, 0.05], [0.4, 0.5, 0.5], [0.04, 0.7, 0.7], 0.078125;
    "green rubber" [0.0, 0.05, 0.0], [0.4, 0.5, 0.4], [0.04, 0.7, 0.04], 0.078125;
    "red rubber" [0.05, 0.0, 0.0], [0.5, 0.4, 0.4], [0.7, 0.04, 0.04], 0.078125;
    "white rubber" [0.05, 0.05, 0.05], [0.5, 0.5, 0.5], [0.7, 0.7, 0.7], 0.078125;
    "yellow rubber" [0.05, 0.05, 0.0], [0.5, 0.5, 0.4], [0.7, 0.7, 0.04], 0.078125;
};

/// The canonical form of a material name: lower case, with `_` and `-` read as spaces.
pub fn canonical_name(name: &str) -> String {
    name.trim()
        .chars()
        .map(|c| match c {
            '_' | '-' => ' ',
            c => c.to_ascii_lowercase(),
        })
        .collect::<String>()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// Looks a name up in the lecture's table (case-insensitive, `_` or `-` for a space).
pub fn lookup(name: &str) -> Option<&'static TableEntry> {
    let wanted = canonical_name(name);
    TABLE.iter().find(|e| e.name == wanted)
}

/// The candidate nearest to `name`, if any is near enough to be a plausible typo.
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let wanted = canonical_name(name);
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(&wanted, &canonical_name(c)), c))
        .filter(|(d, c)| *d <= (c.len() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The material as the shaders' push constants hold it (`glsl/lighting.glsl`,
/// `Draw`): four vec4s, the exponent in `ambient.w`; 64 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuMaterial {
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub emission: [f32; 4],
}

/// `Draw` in `glsl/lighting.glsl`: a draw's push constants.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuDraw {
    pub material: GpuMaterial,
    /// x: the draw's first light in the frame's lights, y: its light count, z: its object.
    pub lights: [u32; 4],
    /// The material's reflect, refract and ior, and the object's reflection
    /// method and views (`optics::codes_of`).
    pub optics: [f32; 4],
}

impl GpuDraw {
    /// The optics of material `m`, as `GpuDraw::optics` has them.
    pub fn optics_of(m: &Material) -> [f32; 4] {
        [m.reflect as f32, m.refract as f32, m.ior as f32, 0.0]
    }
}

impl From<&Material> for GpuMaterial {
    fn from(m: &Material) -> Self {
        let v = |c: DVec3, w: f64| [c.x as f32, c.y as f32, c.z as f32, w as f32];
        Self {
            ambient: v(m.ambient, m.shininess),
            diffuse: v(m.diffuse, 0.0),
            specular: v(m.specular, 0.0),
            emission: v(m.emission, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_the_lectures_24_entries_in_order() {
        assert_eq!(TABLE.len(), 24);
        assert_eq!(TABLE[0].name, "emerald");
        assert_eq!(TABLE[6].name, "brass");
        assert_eq!(TABLE[23].name, "yellow rubber");
        let emerald = lookup("emerald").unwrap();
        assert_eq!(emerald.diffuse, [0.07568, 0.61424, 0.07568]);
        assert!((emerald.exponent() - 76.8).abs() < 1e-12);
        assert!((lookup("pearl").unwrap().exponent() - 11.264).abs() < 1e-12);
        assert_eq!(lookup("black rubber").unwrap().exponent(), 10.0);
    }

    #[test]
    fn names_match_case_and_separator_insensitively() {
        for spelling in [
            "white plastic",
            "White Plastic",
            "white_plastic",
            "WHITE-PLASTIC",
        ] {
            assert_eq!(
                lookup(spelling).unwrap().name,
                "white plastic",
                "{spelling}"
            );
        }
        assert!(lookup("whiteplastic").is_none());
    }

    #[test]
    fn typos_suggest_the_nearest_name() {
        let names = TABLE.iter().map(|e| e.name);
        assert_eq!(nearest("rubyy", names.clone()), Some("ruby"));
        assert_eq!(nearest("emrald", names.clone()), Some("emerald"));
        assert_eq!(
            nearest("white plastik", names.clone()),
            Some("white plastic")
        );
        assert_eq!(nearest("zzzzzzzzzz", names), None);
    }

    #[test]
    fn gpu_material_layout_matches_the_shader() {
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 64);
        assert_eq!(std::mem::offset_of!(GpuMaterial, diffuse), 16);
        assert_eq!(std::mem::offset_of!(GpuMaterial, emission), 48);
        assert_eq!(
            std::mem::size_of::<GpuDraw>(),
            96,
            "within the 128 bytes every device offers"
        );
        assert_eq!(std::mem::offset_of!(GpuDraw, lights), 64);
        assert_eq!(std::mem::offset_of!(GpuDraw, optics), 80);
        let g = GpuMaterial::from(&lookup("emerald").unwrap().material());
        assert_eq!(g.ambient[3], 76.8);
    }
}
