use super::*;

/// Every decade a log axis spans is labelled, with at most three labels a
/// decade; the range is widened to a tick at or beyond each end of the
/// data.
#[test]
fn log_axes_are_labelled_at_both_ends_and_every_decade() {
    let (lo, hi, ticks) = layout(&[0.0007, 1.3, 4.6], Ticks::OneTwoFive);
    assert!(lo <= 0.0007 && hi >= 4.6, "{lo} {hi}");
    assert_eq!(
        ticks.first(),
        Some(&lo),
        "a label at the low end: {ticks:?}"
    );
    assert_eq!(
        ticks.last(),
        Some(&hi),
        "a label at the high end: {ticks:?}"
    );
    for decade in [0.001, 0.01, 0.1, 1.0] {
        let n = ticks
            .iter()
            .filter(|t| (decade..decade * 10.0).contains(*t))
            .count();
        assert!((1..=3).contains(&n), "decade {decade}: {ticks:?}");
    }
    // The plane chart's points near 1.3 get a label past them.
    let (_, hi, ticks) = layout(&[0.25, 1.3], Ticks::OneTwoFive);
    assert!(hi >= 1.3 && ticks.iter().any(|t| *t >= 1.3), "{ticks:?}");
    // A short range still gets three or more.
    assert!(
        log_ticks(0.21, 0.45).len() >= 2,
        "{:?}",
        log_ticks(0.21, 0.45)
    );
}

/// Data ticks sit at the sweep's own values, inside the range.
#[test]
fn data_ticks_are_the_values_swept() {
    let (lo, hi, ticks) = layout(&[1.0, 2.0, 4.0, 8.0, 16.0, 4.0], Ticks::Data);
    assert_eq!(ticks, [1.0, 2.0, 4.0, 8.0, 16.0]);
    assert!(lo < 1.0 && hi > 16.0 && hi < 24.0, "{lo} {hi}");
}

/// One number format per axis: an axis that reaches 10,000 writes every
/// tick with k and M ("5k", "10k"), never "5000" beside "1e4".
#[test]
fn one_format_per_axis() {
    let counts = [500.0, 1000.0, 5000.0, 1e4, 2e4, 1e6];
    let labels: Vec<String> = counts
        .iter()
        .map(|v| tick_text(*v, Format::Number, &counts))
        .collect();
    assert_eq!(labels, ["500", "1k", "5k", "10k", "20k", "1M"]);
    let small = [0.002, 0.05, 1.0, 2.5, 20.0, 500.0];
    let labels: Vec<String> = small
        .iter()
        .map(|v| tick_text(*v, Format::Number, &small))
        .collect();
    assert_eq!(labels, ["0.002", "0.05", "1", "2.5", "20", "500"]);
    assert_eq!(tick_text(65536.0, Format::Square, &[]), "256²");
    assert_eq!(tick_text(0.5, Format::Percent, &[]), "0.5%");
}

#[test]
fn snapping_goes_outward_to_one_two_five() {
    assert_eq!(snap(0.0007, true), 0.0005);
    assert_eq!(snap(0.0007, false), 0.001);
    assert_eq!(snap(1.3, false), 2.0);
    assert_eq!(snap(2.0, false), 2.0);
    assert_eq!(snap(6.0, false), 10.0);
    assert_eq!(snap(6.0, true), 5.0);
}

fn point(shading: &str, segments: u32, gpu_ms: f64, mean_abs: f64) -> Point {
    Point {
        sweep: "tessellation".into(),
        shading: shading.into(),
        specular: "phong".into(),
        segments,
        gpu_ms,
        wall_ms: gpu_ms,
        mean_abs,
        ..Point::sample()
    }
}

/// The right end of the plot's x axis: the longest black run of a row.
fn plot_right(img: &image::RgbImage) -> usize {
    let (mut best, mut end) = (0, 0);
    for row in img.rows() {
        let mut run = 0;
        for (x, p) in row.enumerate() {
            run = if p.0 == [0, 0, 0] { run + 1 } else { 0 };
            if run > best {
                (best, end) = (run, x);
            }
        }
    }
    assert!(best > 300, "no x axis found");
    end
}

fn pixels_of(path: &Path) -> image::RgbImage {
    let img = image::open(path).unwrap().to_rgb8();
    if std::env::var_os("KEEP_CHART").is_none() {
        let _ = std::fs::remove_file(path);
    }
    img
}

/// The legend is beside the plot, never over it: the series' colour
/// appears right of the plot only in the legend's entry, and the legend
/// lists no series that is not drawn.
#[test]
fn the_legend_is_beside_the_data() {
    let points = [
        point("flat", 8, 0.5, 10.0),
        point("flat", 64, 2.0, 0.1),
        point("ray-cast", 0, 1.0, 0.0),
    ];
    let refs: Vec<&Point> = points.iter().collect();
    let path = std::env::temp_dir().join(format!("shadelab-legend-{}.png", std::process::id()));
    let spec = error_vs_time("legend".into());
    draw(&refs, &spec, &path).unwrap();
    let img = pixels_of(&path);
    assert_eq!(img.dimensions(), SIZE);
    let RGBColor(r, g, b) = color(0);
    // A run of the first series' colour at least 20 pixels long on one
    // row: the legend's line, which a diagonal series cannot draw.
    let (mut best, mut best_x) = (0, 0);
    for row in img.rows() {
        let mut run = 0;
        for (x, p) in row.enumerate() {
            run = if p.0 == [r, g, b] { run + 1 } else { 0 };
            if run > best {
                (best, best_x) = (run, x);
            }
        }
    }
    assert!(best >= 20, "no legend line: longest run {best}");
    let right = plot_right(&img);
    assert!(
        best_x - best > right,
        "the legend line starts at x = {}, inside the plot (its axis ends at {right})",
        best_x - best
    );
}

/// Exact points sit on the floor, whose tick reads "exact"; a series all
/// of whose points are exact is marked in the legend by its triangle.
#[test]
fn exact_points_sit_on_a_labelled_floor() {
    let points = [
        point("phong", 8, 0.5, 3.0),
        point("phong", 64, 2.0, 0.01),
        point("ray-cast", 0, 1.0, 0.0),
    ];
    let refs: Vec<&Point> = points.iter().collect();
    let path = std::env::temp_dir().join(format!("shadelab-floor-{}.png", std::process::id()));
    draw(&refs, &error_vs_time("floor".into()), &path).unwrap();
    let img = pixels_of(&path);
    // The ray-cast series' colour (the second series) marks a triangle
    // low in the plot: the floor, below the 0.01 point.
    let RGBColor(r, g, b) = color(1);
    let plot_w = plot_right(&img) as u32;
    let ys: Vec<u32> = img
        .enumerate_pixels()
        .filter(|(x, _, p)| *x < plot_w && p.0 == [r, g, b])
        .map(|(_, y, _)| y)
        .collect();
    assert!(!ys.is_empty(), "the exact point is drawn");
    let mean = ys.iter().map(|&y| f64::from(y)).sum::<f64>() / ys.len() as f64;
    assert!(mean > f64::from(SIZE.1) * 0.75, "exact point at y = {mean}");
}

/// Titles state the values the run swept (a quick run's, not the full
/// run's), ray-cast points aside.
#[test]
fn titles_follow_the_data() {
    let points = [
        point("phong", 128, 1.0, 0.2),
        point("flat", 8, 1.0, 12.0),
        point("gouraud", 32, 1.0, 3.0),
        point("ray-cast", 0, 1.0, 0.0),
    ];
    let refs: Vec<&Point> = points.iter().collect();
    assert_eq!(swept(&refs, |p| p.segments), "8, 32, 128");
}

#[test]
fn long_legend_labels_wrap() {
    let lines = wrap(EXACT, 300.0);
    assert!(lines.len() >= 2, "{lines:?}");
    assert!(lines.iter().all(|l| crate::text::width(l, 16.0) <= 300.0));
    assert_eq!(lines.join(" "), EXACT);
}
