//! What a mesh file carries besides triangles: the materials of its faces
//! (an OBJ's `usemtl` groups, a glTF's primitives), by slot. The readers
//! are `obj`, `ply`, `stl` and `gltf`; `mesh::load_file` picks one.

use crate::material::Material;

/// One material slot of a mesh file.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The file's name for it ("(no material)" for slot 0).
    pub name: String,
    pub material: Material,
    /// Some face of the file uses it.
    pub used: bool,
    /// Its texture maps, not yet read (`mesh::split_by_file_material`
    /// reads them): the diffuse map, and the specular and emission maps.
    pub texture: Option<crate::texture::TextureRef>,
    pub specular_texture: Option<crate::texture::TextureRef>,
    pub emission_texture: Option<crate::texture::TextureRef>,
}

/// A mesh file's materials: slot 0 is faces with none (or one the file
/// cannot resolve), with the default material; and what was not used.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileMaterials {
    pub parts: Vec<Part>,
    /// One line per file: keys or features read past, materials not found.
    pub warnings: Vec<String>,
}

impl FileMaterials {
    /// Whether any face has a material of the file's own.
    pub fn any(&self) -> bool {
        self.parts.iter().skip(1).any(|p| p.used)
    }
}
