//! The scene file's TOML schema as serde types. Every field has a default, and
//! unknown keys are errors. Values that must be finite are `Num`s, so a NaN or
//! an inf is rejected by the parser with the value's position.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

pub use crate::modes::{ColorSpace, Interpolation, OutputFormat, Shading};

/// A finite number (TOML accepts `nan` and `inf`; the scene does not).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        if v.is_finite() {
            Ok(Num(v))
        } else {
            Err(de::Error::custom(format!(
                "expected a finite number, found {v}"
            )))
        }
    }
}

pub type Vec3 = [Num; 3];

pub fn v3(v: Vec3) -> glam::DVec3 {
    glam::DVec3::new(v[0].0, v[1].0, v[2].0)
}

const fn n3(x: f64, y: f64, z: f64) -> Vec3 {
    [Num(x), Num(y), Num(z)]
}

fn spanned<T>(value: T) -> Spanned<T> {
    // Default values have no place in the file; the empty span maps to 1:1.
    Spanned::new(0..0, value)
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RawScene {
    pub output: RawOutput,
    pub camera: RawCamera,
    pub lighting: RawLighting,
    #[serde(rename = "light")]
    pub lights: Vec<Spanned<RawLight>>,
    #[serde(rename = "object")]
    pub objects: Vec<Spanned<RawObject>>,
    pub materials: BTreeMap<String, Spanned<RawMaterial>>,
    pub environment: RawEnvironment,
}

/// `[environment]`: what a reflected or refracted ray sees when it meets
/// nothing.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawEnvironment {
    /// Default: the output's background (black, if it is transparent).
    pub color: Option<Color>,
    /// An equirectangular PNG, relative to the scene file: what a ray sees
    /// in each direction (world space), instead of `color`.
    pub image: Option<Spanned<String>>,
    /// Show the environment where nothing is drawn, each pixel what its
    /// ray sees, as reflections do (instead of `[output] background`).
    pub background: Spanned<bool>,
}

impl Default for RawEnvironment {
    fn default() -> Self {
        Self {
            color: None,
            image: None,
            background: spanned(false),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawOutput {
    pub width: Spanned<u32>,
    pub height: Spanned<u32>,
    pub background: Background,
    /// Write alpha: 0 where nothing was drawn.
    pub alpha: bool,
    /// Samples a pixel: 1, or 2, 4 or 8 for multisampled anti-aliasing.
    pub samples: Spanned<u32>,
    pub format: OutputFormat,
    pub dither: bool,
    pub color_space: ColorSpace,
}

/// `[output] background`: a colour, or `"transparent"` (black, with alpha).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Background(pub Option<glam::DVec3>);

impl<'de> Deserialize<'de> for Background {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Background;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour or \"transparent\"")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Background, E> {
                if s == "transparent" {
                    return Ok(Background(None));
                }
                crate::color::parse_string(s)
                    .map(|c| Background(Some(c)))
                    .map_err(|e| E::custom(format!("{e} (or \"transparent\")")))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, seq: A) -> Result<Background, A::Error> {
                Color::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(|c| Background(Some(c.0)))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Background, A::Error> {
                Color::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(|c| Background(Some(c.0)))
            }
        }
        d.deserialize_any(V)
    }
}

impl Default for RawOutput {
    fn default() -> Self {
        Self {
            width: spanned(800),
            height: spanned(600),
            background: Background(Some(glam::DVec3::ZERO)),
            alpha: false,
            samples: spanned(1),
            format: OutputFormat::Rgba8,
            dither: false,
            color_space: ColorSpace::Linear,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    Perspective,
    Orthographic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawCamera {
    /// Place the camera so every object fills the view (`Camera::fit`).
    pub fit: bool,
    pub eye: Spanned<Vec3>,
    pub target: Spanned<Vec3>,
    pub up: Spanned<Vec3>,
    pub projection: Projection,
    pub fov_y: Spanned<Num>,
    pub height: Spanned<Num>,
    pub near: Spanned<Num>,
    pub far: Spanned<Num>,
}

impl Default for RawCamera {
    fn default() -> Self {
        Self {
            fit: false,
            eye: spanned(n3(0.0, 0.0, 5.0)),
            target: spanned(n3(0.0, 0.0, 0.0)),
            up: spanned(n3(0.0, 1.0, 0.0)),
            projection: Projection::Perspective,
            fov_y: spanned(Num(45.0)),
            height: spanned(Num(4.0)),
            near: spanned(Num(0.1)),
            far: spanned(Num(100.0)),
        }
    }
}

/// The specular term: Phong's (R.V)^n or Blinn's (N.H)^n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum SpecularModel {
    BlinnPhong,
    Phong,
}

impl SpecularModel {
    pub fn name(self) -> &'static str {
        match self {
            SpecularModel::BlinnPhong => "blinn-phong",
            SpecularModel::Phong => "phong",
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawLighting {
    pub shading: Shading,
    pub model: SpecularModel,
    pub global_ambient: Intensity,
    pub local_viewer: bool,
    pub interpolation: Interpolation,
    pub specialize: bool,
    pub quality: Quality,
    /// For `quality = "auto"`: the P99 error allowed against the analytic
    /// reference, as a fraction of full scale (default 1/255).
    pub tolerance: Spanned<Num>,
    /// Texels a side of each shadow map (each cube face for a point light).
    pub shadow_map: Spanned<u32>,
    pub shadow_filter: Option<ShadowFilter>,
    pub shadow_method: Spanned<ShadowMethod>,
    pub reflection_method: Spanned<ReflectionMethod>,
    /// Texels a side of each face of a reflector's cube map.
    pub cube_map: Spanned<u32>,
    /// The most texels texture maps are filtered across anisotropically
    /// (1: isotropic, as the CPU reference filters).
    pub anisotropy: Spanned<u32>,
}

/// How reflected and refracted rays find what they see (`crate::optics`):
/// `ray-cast` traces them against the exact shapes (every object must be a
/// built-in sphere or plane); `cube-map` looks them up in six views rendered
/// from each reflector's centre; `planar` looks the mirror ray up in the
/// scene rendered from the camera mirrored in the reflector (a built-in
/// plane); `auto` mirrors planes, ray-casts the rest where it can, and
/// cube-maps them otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReflectionMethod {
    #[default]
    Auto,
    CubeMap,
    Planar,
    RayCast,
}

impl ReflectionMethod {
    pub fn name(self) -> &'static str {
        match self {
            ReflectionMethod::Auto => "auto",
            ReflectionMethod::CubeMap => "cube-map",
            ReflectionMethod::Planar => "planar",
            ReflectionMethod::RayCast => "ray-cast",
        }
    }
}

/// How shadows are found: `map` draws every caster into shadow maps;
/// `ray-cast` tests each shadow ray against the exact shapes of built-in
/// spheres, planes and cubes (every caster must be one); `auto` ray-casts
/// those and maps the rest (`crate::shadows`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadowMethod {
    #[default]
    Auto,
    Map,
    RayCast,
}

impl ShadowMethod {
    pub fn name(self) -> &'static str {
        match self {
            ShadowMethod::Auto => "auto",
            ShadowMethod::Map => "map",
            ShadowMethod::RayCast => "ray-cast",
        }
    }
}

/// How a shadow map is read: one depth comparison, or the fraction of a
/// texel neighbourhood that is lit (percentage-closer filtering).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowFilter {
    None,
    #[default]
    Pcf,
}

/// How normals reach eye space: the inverse transpose of the model-view
/// matrix (right), or the model-view matrix itself, which the lecture's
/// "Normal Transformation" shows is wrong under non-uniform scale (kept to
/// demonstrate and measure that failure).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormalMatrix {
    InverseTranspose,
    ModelView,
}

/// `fixed`: shading and tessellation as given; `auto`: the cheapest that
/// keeps the estimated error within the tolerance (`crate::quality`).
/// How an object's surface is drawn: as its triangles, or (built-in spheres
/// only) ray-cast per fragment inside a bounding polyhedron, so that every
/// pixel is lit at the exact surface point with the exact normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Surface {
    #[default]
    Mesh,
    RayCast,
}

impl Surface {
    pub fn name(self) -> &'static str {
        match self {
            Surface::Mesh => "mesh",
            Surface::RayCast => "ray-cast",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Quality {
    Fixed,
    Auto,
}

impl Default for RawLighting {
    fn default() -> Self {
        Self {
            shading: Shading::Phong,
            model: SpecularModel::BlinnPhong,
            global_ambient: ColorOf(glam::DVec3::splat(0.2)),
            local_viewer: true,
            interpolation: Interpolation::Perspective,
            specialize: true,
            quality: Quality::Fixed,
            tolerance: spanned(Num(1.0 / 255.0)),
            shadow_map: spanned(2048),
            shadow_filter: None,
            shadow_method: spanned(ShadowMethod::Auto),
            reflection_method: spanned(ReflectionMethod::Auto),
            cube_map: spanned(256),
            anisotropy: spanned(1),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LightType {
    Directional,
    Point,
    Spot,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawLight {
    #[serde(rename = "type")]
    pub kind: LightType,
    pub position: Vec3,
    pub to_light: Spanned<Vec3>,
    pub direction: Spanned<Vec3>,
    pub cutoff: Spanned<Num>,
    pub exponent: Spanned<Num>,
    pub ambient: Intensity,
    pub diffuse: Intensity,
    pub specular: Intensity,
    pub attenuation: Spanned<Vec3>,
    /// Objects between a surface point and this light block its diffuse
    /// and specular terms.
    pub shadow: bool,
}

impl Default for RawLight {
    fn default() -> Self {
        Self {
            kind: LightType::Point,
            position: n3(2.0, 3.0, 4.0),
            to_light: spanned(n3(0.0, 0.0, 1.0)),
            direction: spanned(n3(0.0, -1.0, 0.0)),
            cutoff: spanned(Num(30.0)),
            exponent: spanned(Num(10.0)),
            ambient: ColorOf(glam::DVec3::ZERO),
            diffuse: ColorOf(glam::DVec3::ONE),
            specular: ColorOf(glam::DVec3::ONE),
            attenuation: spanned(n3(1.0, 0.0, 0.0)),
            shadow: false,
        }
    }
}

impl LightType {
    pub fn name(self) -> &'static str {
        match self {
            LightType::Directional => "directional",
            LightType::Point => "point",
            LightType::Spot => "spot",
        }
    }
}

/// Where vertex normals come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normals {
    /// The normalised sum of the adjacent faces' normals.
    Smooth,
    /// Each face's own normal.
    Flat,
    /// The OBJ file's normals, or a built-in primitive's exact ones.
    File,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Cull {
    None,
    Back,
    /// Back faces are culled exactly when the mesh is closed and wound
    /// outward (`mesh::closed`): the default, decided per mesh when it is built.
    Auto,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawObject {
    pub mesh: Spanned<String>,
    pub segments: Spanned<u32>,
    pub subdivisions: Spanned<u32>,
    pub subdivide: Spanned<u32>,
    pub normals: Option<Normals>,
    /// Merge coincident vertices of a mesh file before smooth normals are
    /// derived; default: when the file has no normals of its own.
    pub weld: Option<bool>,
    /// How far apart (object units) two vertices may be and still weld.
    pub weld_tolerance: Spanned<Num>,
    pub material: Spanned<MaterialRef>,
    pub shading: Option<Shading>,
    pub model: Option<SpecularModel>,
    pub interpolation: Option<Interpolation>,
    pub cull: Option<Cull>,
    pub quality: Option<Quality>,
    pub surface: Option<Spanned<Surface>>,
    pub normal_matrix: NormalMatrix,
    pub translate: Spanned<Vec3>,
    pub rotate: Spanned<Vec3>,
    pub scale: Spanned<Vec3>,
    pub cast_shadows: bool,
    pub receive_shadows: bool,
    /// A texture map (PNG or JPEG, relative to the scene's folder) that
    /// modulates the material's ambient and diffuse colours.
    pub texture: Option<Spanned<String>>,
    pub texture_wrap: Option<crate::texture::Wrap>,
    /// Magnification and minification, and between mip levels.
    pub texture_filter: Option<crate::texture::Filter>,
    /// A mesh file's vertex colours replace its ambient and diffuse.
    pub vertex_colors: bool,
}

impl Default for RawObject {
    fn default() -> Self {
        Self {
            mesh: spanned("sphere".into()),
            segments: spanned(64),
            subdivisions: spanned(1),
            subdivide: spanned(0),
            normals: None,
            weld: None,
            weld_tolerance: spanned(Num(0.0)),
            material: spanned(MaterialRef::Default),
            shading: None,
            model: None,
            interpolation: None,
            cull: None,
            quality: None,
            surface: None,
            normal_matrix: NormalMatrix::InverseTranspose,
            translate: spanned(n3(0.0, 0.0, 0.0)),
            rotate: spanned(n3(0.0, 0.0, 0.0)),
            scale: spanned(n3(1.0, 1.0, 1.0)),
            cast_shadows: true,
            receive_shadows: true,
            texture: None,
            texture_wrap: None,
            texture_filter: None,
            vertex_colors: true,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawMaterial {
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    pub emission: Color,
    /// The specular exponent (as in GL's `GL_SHININESS`, 0..128 and beyond).
    pub shininess: Spanned<Num>,
    pub reflect: Spanned<Num>,
    pub refract: Spanned<Num>,
    pub ior: Spanned<Num>,
}

/// Whether a value reaches the GPU's 32-bit floats as a finite number: the
/// one guard, applied to every value the shaders receive, at its own place.
pub fn fits_f32(x: f64) -> bool {
    (x as f32).is_finite()
}

impl RawMaterial {
    /// The material, checked as scenes and material files both require:
    /// on failure, the span of the value at fault and the message.
    pub fn resolve(&self) -> Result<crate::material::Material, (std::ops::Range<usize>, String)> {
        let shininess = self.shininess.get_ref().0;
        if shininess < 0.0 {
            return Err((
                self.shininess.span(),
                "shininess must be non-negative".into(),
            ));
        }
        if !fits_f32(shininess) {
            return Err((
                self.shininess.span(),
                format!("shininess {shininess:e} overflows the GPU's 32-bit floats"),
            ));
        }
        let share = |v: &Spanned<Num>, what: &str| {
            let x = v.get_ref().0;
            if (0.0..=1.0).contains(&x) {
                Ok(x)
            } else {
                Err((v.span(), format!("{what} must be 0 to 1, found {x}")))
            }
        };
        let reflect = share(&self.reflect, "reflect")?;
        let refract = share(&self.refract, "refract")?;
        if reflect + refract > 1.0 + 1e-12 {
            return Err((
                self.refract.span(),
                format!("reflect + refract must be at most 1, found {reflect} + {refract}"),
            ));
        }
        let ior = self.ior.get_ref().0;
        if !(1.0..=3.0).contains(&ior) {
            return Err((self.ior.span(), format!("ior must be 1 to 3, found {ior}")));
        }
        Ok(crate::material::Material {
            ambient: self.ambient.0,
            diffuse: self.diffuse.0,
            specular: self.specular.0,
            emission: self.emission.0,
            shininess,
            reflect,
            refract,
            ior,
        })
    }
}

impl Default for RawMaterial {
    fn default() -> Self {
        let m = crate::material::Material::default();
        Self {
            ambient: ColorOf(m.ambient),
            diffuse: ColorOf(m.diffuse),
            specular: ColorOf(m.specular),
            emission: ColorOf(m.emission),
            shininess: spanned(Num(m.shininess)),
            reflect: spanned(Num(m.reflect)),
            refract: spanned(Num(m.refract)),
            ior: spanned(Num(m.ior)),
        }
    }
}

/// A colour as a scene gives it: `[r, g, b]`, `"#rrggbb"`, `{ hsv = [h, s, v] }`,
/// `{ hsl = [h, s, l] }` or `{ cmyk = [c, m, y, k] }` (hue in degrees, the rest
/// in 0..1). `HDR` colours (light intensities and the global ambient) may
/// exceed 1 when given as `[r, g, b]`; they are never negative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorOf<const HDR: bool>(pub glam::DVec3);

/// The largest light intensity component accepted.
pub const MAX_INTENSITY: f64 = 1e6;

/// Reflectances and the background: every component in 0..1.
pub type Color = ColorOf<false>;
/// Light colours: non-negative, and may exceed 1.
pub type Intensity = ColorOf<true>;

impl<'de, const HDR: bool> Deserialize<'de> for ColorOf<HDR> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use crate::color::{self, Model};
        struct ColorVisitor<const HDR: bool>;
        impl<'de, const HDR: bool> Visitor<'de> for ColorVisitor<HDR> {
            type Value = ColorOf<HDR>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour: [r, g, b], \"#rrggbb\", { hsv = [h, s, v] }, { hsl = [h, s, l] } or { cmyk = [c, m, y, k] }")
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                if v.len() != 3 {
                    return Err(de::Error::custom(format!(
                        "a colour has 3 components [r, g, b], found {}",
                        v.len()
                    )));
                }
                if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                    return Err(de::Error::custom(format!(
                        "colour component {bad} is not finite"
                    )));
                }
                // Intensities are capped so that no sum of terms can overflow
                // the GPU's f32 (16 lights of at most 1e6 stay far below it).
                let ok = |x: &f64| {
                    if HDR {
                        (0.0..=MAX_INTENSITY).contains(x)
                    } else {
                        (0.0..=1.0).contains(x)
                    }
                };
                if !v.iter().all(ok) {
                    let range = if HDR { "in 0..1e6" } else { "in 0..1" };
                    return Err(de::Error::custom(format!(
                        "colour components must be {range}, found {v:?}"
                    )));
                }
                Ok(ColorOf(glam::DVec3::new(v[0], v[1], v[2])))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                color::parse_string(s).map(ColorOf).map_err(E::custom)
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let Some(key) = map.next_key::<String>()? else {
                    return Err(de::Error::custom("an empty table is not a colour"));
                };
                let model = match key.as_str() {
                    "rgb" => Model::Rgb,
                    "hsv" => Model::Hsv,
                    "hsl" => Model::Hsl,
                    "cmyk" => Model::Cmyk,
                    other => {
                        return Err(de::Error::custom(format!(
                            "unknown colour model `{other}`: expected rgb, hsv, hsl or cmyk"
                        )))
                    }
                };
                let v: Vec<f64> = map.next_value()?;
                if map.next_key::<String>()?.is_some() {
                    return Err(de::Error::custom(
                        "a colour table has one key: rgb, hsv, hsl or cmyk",
                    ));
                }
                color::from_model(model, &v)
                    .map(ColorOf)
                    .map_err(de::Error::custom)
            }
        }
        d.deserialize_any(ColorVisitor::<HDR>)
    }
}

/// `material = "ruby"` or `material = { diffuse = [...], ... }`.
#[derive(Debug)]
pub enum MaterialRef {
    Default,
    Name(String),
    Inline(RawMaterial),
}

impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct RefVisitor;
        impl<'de> Visitor<'de> for RefVisitor {
            type Value = MaterialRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a material name or a table of material properties")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<MaterialRef, E> {
                Ok(MaterialRef::Name(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MaterialRef, A::Error> {
                RawMaterial::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(MaterialRef::Inline)
            }
        }
        d.deserialize_any(RefVisitor)
    }
}
