//! The PDF, converted from the SVG (svg2pdf), canonical so that it is byte-stable.

use std::sync::{Arc, OnceLock};

/// The figure's PDF, converted from its SVG (svg2pdf), the font embedded.
pub fn pdf(svg: &str) -> Result<Vec<u8>, String> {
    use svg2pdf::usvg;
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let db = DB
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(dejavu::sans::regular().to_vec());
            db.set_sans_serif_family("DejaVu Sans");
            Arc::new(db)
        })
        .clone();
    let options = usvg::Options {
        fontdb: db,
        font_family: "DejaVu Sans".to_string(),
        ..Default::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| e.to_string())?;
    // An SVG pixel is a CSS pixel, 1/96 in: a 3.5 in figure is a 3.5 in page.
    let page = svg2pdf::PageOptions { dpi: 96.0 };
    let pdf = svg2pdf::to_pdf(&tree, svg2pdf::ConversionOptions::default(), page)
        .map_err(|e| e.to_string())?;
    canonical_pdf(&pdf)
}

/// The PDF with every dictionary's keys in order: svg2pdf lists a page's resources in
/// hash-map order, which changes from process to process, and a run's files are the
/// same bytes on every run.
fn canonical_pdf(pdf: &[u8]) -> Result<Vec<u8>, String> {
    fn sorted(o: &mut lopdf::Object) {
        match o {
            lopdf::Object::Dictionary(d) => sort_dictionary(d),
            lopdf::Object::Stream(s) => sort_dictionary(&mut s.dict),
            lopdf::Object::Array(a) => a.iter_mut().for_each(sorted),
            _ => {}
        }
    }
    fn sort_dictionary(d: &mut lopdf::Dictionary) {
        let mut entries: Vec<(Vec<u8>, lopdf::Object)> =
            d.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        for (_, v) in entries.iter_mut() {
            sorted(v);
        }
        *d = entries.into_iter().collect();
    }
    let mut doc = lopdf::Document::load_mem(pdf).map_err(|e| e.to_string())?;
    for o in doc.objects.values_mut() {
        sorted(o);
    }
    sort_dictionary(&mut doc.trailer);
    let mut out = Vec::with_capacity(pdf.len());
    doc.save_to(&mut out).map_err(|e| e.to_string())?;
    Ok(out)
}
