//! Typed rows of the output files and their writers (atomic: temp file + rename).
//!
//! - `stations.csv`: `md,north,east,tvd,nn,ee,vv,ne,nv,ev,hh,ll,aa,hl,ha,la`, one row per
//!   station; MD and positions in the trajectory's depth unit, covariances in m^2.
//! - `sources.csv`: `md,source,nn,ee,vv,ne,nv,ev` for every source at every station.

use crate::covariance::{PositionCovariances, six};
use crate::error::{Error, Result};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One row of `stations.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[allow(missing_docs)]
pub struct StationRow {
    pub md: f64,
    pub north: f64,
    pub east: f64,
    pub tvd: f64,
    pub nn: f64,
    pub ee: f64,
    pub vv: f64,
    pub ne: f64,
    pub nv: f64,
    pub ev: f64,
    pub hh: f64,
    pub ll: f64,
    pub aa: f64,
    pub hl: f64,
    pub ha: f64,
    pub la: f64,
}

/// One row of `sources.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(missing_docs)]
pub struct SourceRow {
    pub md: f64,
    pub source: String,
    pub nn: f64,
    pub ee: f64,
    pub vv: f64,
    pub ne: f64,
    pub nv: f64,
    pub ev: f64,
}

impl PositionCovariances {
    /// The rows of `stations.csv`.
    pub fn station_rows(&self) -> Vec<StationRow> {
        (0..self.len())
            .map(|k| {
                let p = &self.points[k];
                let n = six(&self.total[k]);
                let h = six(&self.hla(k));
                StationRow {
                    md: p.md,
                    north: p.pos.x,
                    east: p.pos.y,
                    tvd: p.pos.z,
                    nn: n[0],
                    ee: n[1],
                    vv: n[2],
                    ne: n[3],
                    nv: n[4],
                    ev: n[5],
                    hh: h[0],
                    ll: h[1],
                    aa: h[2],
                    hl: h[3],
                    ha: h[4],
                    la: h[5],
                }
            })
            .collect()
    }

    /// The rows of `sources.csv`, station by station, sources in model order.
    pub fn source_rows(&self) -> Vec<SourceRow> {
        let mut v = Vec::with_capacity(self.len() * self.sources.len());
        for k in 0..self.len() {
            for s in &self.sources {
                let c = six(&s.nev[k]);
                v.push(SourceRow {
                    md: self.points[k].md,
                    source: s.code.clone(),
                    nn: c[0],
                    ee: c[1],
                    vv: c[2],
                    ne: c[3],
                    nv: c[4],
                    ev: c[5],
                });
            }
        }
        v
    }
}

/// Write bytes to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp: PathBuf = match dir {
        Some(d) => d.join(format!(".{name}.{}.tmp", std::process::id())),
        None => PathBuf::from(format!(".{name}.{}.tmp", std::process::id())),
    };
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(io)
}

/// Serialize rows to CSV bytes (header from the field names).
pub fn csv_bytes<T: Serialize>(rows: &[T], path: &Path) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|source| Error::Csv {
            path: path.to_path_buf(),
            source,
        })?;
    }
    w.into_inner().map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e.into_error(),
    })
}

/// Write `stations.csv` and `sources.csv` into `dir` (created if missing).
pub fn write_tables(cov: &PositionCovariances, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let p = dir.join("stations.csv");
    write_atomic(&p, &csv_bytes(&cov.station_rows(), &p)?)?;
    let p = dir.join("sources.csv");
    write_atomic(&p, &csv_bytes(&cov.source_rows(), &p)?)?;
    Ok(())
}
