//! glTF accessors, read by shadelab itself: every component type glTF 2.0
//! and KHR_mesh_quantization allow (normalized integers mapped to 0..1 or
//! -1..1, the others to their values), byte strides, an accessor without a
//! buffer view (zeros), and sparse substitution. `check` bounds every byte
//! an accessor names first, so `read` cannot fail or read out of range.

use ::gltf::json::accessor::{ComponentType, Type};
use ::gltf::json::validation::Checked::Valid;
use ::gltf::json::Root;

/// The components of accessor `a`'s elements, each as an f64, element
/// after element (`components` of each).
pub struct Read {
    pub components: usize,
    pub values: Vec<f64>,
}

impl Read {
    /// Element `i`, as `N` components (0 past what it has).
    pub fn get<const N: usize>(&self, i: usize) -> [f64; N] {
        std::array::from_fn(|k| {
            if k < self.components {
                self.values[i * self.components + k]
            } else {
                0.0
            }
        })
    }

    pub fn len(&self) -> usize {
        self.values.len() / self.components.max(1)
    }
}

fn size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// A component's value at the start of `b` (little-endian).
fn component(b: &[u8], c: ComponentType, normalized: bool) -> f64 {
    let v = match c {
        ComponentType::I8 => f64::from(b[0] as i8),
        ComponentType::U8 => f64::from(b[0]),
        ComponentType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
        ComponentType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
        ComponentType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    };
    if !normalized {
        return v;
    }
    // glTF 2.0, 3.11: c = max(v / (2^(b-1) - 1), -1) for signed, v / (2^b - 1) for unsigned.
    match c {
        ComponentType::I8 => (v / 127.0).max(-1.0),
        ComponentType::U8 => v / 255.0,
        ComponentType::I16 => (v / 32767.0).max(-1.0),
        ComponentType::U16 => v / 65535.0,
        _ => v,
    }
}

/// The byte range `offset..offset + len` within buffer view `v`, as an
/// error naming `what` where it is not.
fn within_view(
    root: &Root,
    v: usize,
    offset: u64,
    len: u64,
    what: &str,
) -> std::result::Result<(), String> {
    let view = root.buffer_views.get(v).ok_or_else(|| {
        format!(
            "{what} names bufferViews[{v}], but there are {}",
            root.buffer_views.len()
        )
    })?;
    let end = offset.saturating_add(len);
    if end > view.byte_length.0 {
        return Err(format!(
            "{what} ends at byte {end} of bufferViews[{v}], past its {}",
            view.byte_length.0
        ));
    }
    Ok(())
}

/// Accessor `a`'s sparse storage lies within its buffer views, with at
/// most the accessor's count of substitutions, of a valid index type.
/// (The base view is checked with every accessor by `check_ranges`.)
pub fn check(root: &Root, a: usize) -> std::result::Result<(), String> {
    let accessor = &root.accessors[a];
    let Some(sparse) = &accessor.sparse else {
        return Ok(());
    };
    let (Valid(c), Valid(t)) = (&accessor.component_type, &accessor.type_) else {
        return Err(format!("accessors[{a}] has an invalid type"));
    };
    let count = sparse.count.0;
    if count > accessor.count.0 {
        return Err(format!(
            "accessors[{a}].sparse.count is {count}, more than its {} elements",
            accessor.count.0
        ));
    }
    let Valid(index) = &sparse.indices.component_type else {
        return Err(format!("accessors[{a}].sparse.indices has an invalid type"));
    };
    within_view(
        root,
        sparse.indices.buffer_view.value(),
        sparse.indices.byte_offset.0,
        count.saturating_mul(size(index.0) as u64),
        &format!("accessors[{a}].sparse.indices"),
    )?;
    within_view(
        root,
        sparse.values.buffer_view.value(),
        sparse.values.byte_offset.0,
        count.saturating_mul((size(c.0) * t.multiplicity()) as u64),
        &format!("accessors[{a}].sparse.values"),
    )
}

/// The bytes of buffer view `v` from `offset` (checked to be there).
fn view_bytes<'a>(root: &Root, buffers: &'a [Vec<u8>], v: usize, offset: u64) -> &'a [u8] {
    let view = &root.buffer_views[v];
    let start = view.byte_offset.map_or(0, |o| o.0) + offset;
    &buffers[view.buffer.value()][start as usize..]
}

/// Accessor `a`'s elements, with its sparse substitutions (`check_ranges`
/// and `check` have bounded every byte read).
pub fn read(root: &Root, buffers: &[Vec<u8>], a: usize) -> Read {
    read_first(root, buffers, a, usize::MAX)
}

/// `read` of at most the first `most` elements (the caller bounds what
/// the file's count would allocate).
pub fn read_first(root: &Root, buffers: &[Vec<u8>], a: usize, most: usize) -> Read {
    let accessor = &root.accessors[a];
    let (Valid(c), Valid(t)) = (&accessor.component_type, &accessor.type_) else {
        unreachable!("validation refuses an invalid accessor type")
    };
    let (c, n) = (c.0, t.multiplicity());
    let count = (accessor.count.0 as usize).min(most);
    let element = size(c) * n;
    let mut values = vec![0.0; count * n];
    if let Some(v) = &accessor.buffer_view {
        let stride = root.buffer_views[v.value()]
            .byte_stride
            .map_or(element, |s| s.0);
        let bytes = view_bytes(
            root,
            buffers,
            v.value(),
            accessor.byte_offset.map_or(0, |o| o.0),
        );
        for i in 0..count {
            for k in 0..n {
                let at = i * stride + k * size(c);
                values[i * n + k] = component(&bytes[at..], c, accessor.normalized);
            }
        }
    }
    if let Some(sparse) = &accessor.sparse {
        let Valid(index) = &sparse.indices.component_type else {
            unreachable!("`check` refuses an invalid index type")
        };
        let indices = view_bytes(
            root,
            buffers,
            sparse.indices.buffer_view.value(),
            sparse.indices.byte_offset.0,
        );
        let substitutes = view_bytes(
            root,
            buffers,
            sparse.values.buffer_view.value(),
            sparse.values.byte_offset.0,
        );
        for s in 0..sparse.count.0 as usize {
            let i = component(&indices[s * size(index.0)..], index.0, false) as usize;
            // An index past the elements substitutes nothing.
            if i < count {
                for k in 0..n {
                    let at = s * element + k * size(c);
                    values[i * n + k] = component(&substitutes[at..], c, accessor.normalized);
                }
            }
        }
    }
    Read {
        components: n,
        values,
    }
}

/// Whether accessor `a` is of one of `types` with one of `components`.
pub fn is(root: &Root, a: usize, types: &[Type], components: &[ComponentType]) -> bool {
    let accessor = &root.accessors[a];
    matches!(&accessor.type_, Valid(t) if types.contains(t))
        && matches!(&accessor.component_type, Valid(c) if components.contains(&c.0))
}
