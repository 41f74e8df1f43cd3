//! PNG and base64 with the `png` and `base64` crates: a figure's RGB
//! pixels (fast deflate and adaptive row filters), an 8-bit indexed image
//! with one transparent index (a heat map embedded in an SVG), and the
//! standard base64 alphabet with padding for `data:` URIs.

use std::io::Write;

use base64::Engine as _;

/// Write `rgb` (3 bytes a pixel, rows top to bottom) as a `w` × `h` PNG.
pub(crate) fn write_rgb(out: impl Write, (w, h): (u32, u32), rgb: &[u8]) -> std::io::Result<()> {
    let mut enc = png::Encoder::new(out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::FilterType::Sub);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

/// An 8-bit indexed PNG of `w` × `h` indices `px` (rows top to bottom)
/// into `palette`; the index `transparent` is drawn transparent.
pub(crate) fn indexed(
    (w, h): (u32, u32),
    px: &[u8],
    palette: &[[u8; 3]],
    transparent: u8,
) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Indexed);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_palette(palette.concat());
    let mut trns = vec![255u8; usize::from(transparent) + 1];
    trns[usize::from(transparent)] = 0;
    enc.set_trns(trns);
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::FilterType::NoFilter);
    let mut writer = enc.write_header()?;
    writer.write_image_data(px)?;
    writer.finish()?;
    Ok(out)
}

/// Standard base64 (`A–Z a–z 0–9 + /`, padded with `=`) of `bytes`.
pub(crate) fn base64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// A `data:image/png;base64,` URI of a PNG.
pub(crate) fn data_uri(png: &[u8]) -> String {
    format!("data:image/png;base64,{}", base64(png))
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_of_known_strings() {
        assert_eq!(super::base64(b""), "");
        assert_eq!(super::base64(b"f"), "Zg==");
        assert_eq!(super::base64(b"fo"), "Zm8=");
        assert_eq!(super::base64(b"foo"), "Zm9v");
        assert_eq!(super::base64(b"foobar"), "Zm9vYmFy");
    }

    /// Both encoders' images decode to the pixels they were given.
    #[test]
    fn png_round_trips() {
        let decode = |bytes: &[u8]| {
            let mut d = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()));
            d.set_transformations(png::Transformations::IDENTITY);
            let mut r = d.read_info().unwrap();
            let mut buf = vec![0; r.output_buffer_size()];
            let info = r.next_frame(&mut buf).unwrap();
            buf.truncate(info.buffer_size());
            (
                info.width,
                info.height,
                info.color_type,
                buf,
                r.info().trns.clone(),
            )
        };
        let rgb: Vec<u8> = (0..7 * 5 * 3).map(|i| (i * 37 % 256) as u8).collect();
        let mut file = Vec::new();
        super::write_rgb(&mut file, (7, 5), &rgb).unwrap();
        let (w, h, c, px, _) = decode(&file);
        assert_eq!((w, h, c, px), (7, 5, png::ColorType::Rgb, rgb));
        let levels: Vec<u8> = (0..9 * 4).map(|i| (i % 3) as u8).collect();
        let palette = [[68, 1, 84], [253, 231, 37], [255, 255, 255]];
        let file = super::indexed((9, 4), &levels, &palette, 2).unwrap();
        let (w, h, c, px, trns) = decode(&file);
        assert_eq!((w, h, c, px), (9, 4, png::ColorType::Indexed, levels));
        assert_eq!(trns.as_deref(), Some(&[255, 255, 0][..]));
    }
}
