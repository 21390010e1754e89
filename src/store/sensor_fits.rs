//! The sensor-to-joint offsets each sensor take was imported with
//! (`standardise::stored_fits` writes and reads the text), so that `joints`
//! shows the centres of the take's session calibration.

use super::{Store, StoreError};
use rusqlite::{OptionalExtension, params};

/// One row per sensor take; deleted with its take.
pub(crate) const SENSOR_FITS_TABLE: &str = "CREATE TABLE IF NOT EXISTS sensor_fits (
    take_id INTEGER PRIMARY KEY REFERENCES takes(id) ON DELETE CASCADE,
    fits TEXT NOT NULL
);";

impl Store {
    /// The stored offsets text of take `take_id`: `None` for a skeletal take, a
    /// sensor take imported before offsets were stored, or a file written before
    /// the table existed and opened read-only.
    pub fn sensor_fits(&self, take_id: i64) -> Result<Option<String>, StoreError> {
        if !super::schema::has_table(&self.conn, "sensor_fits")? {
            return Ok(None);
        }
        Ok(self
            .conn
            .query_row(
                "SELECT fits FROM sensor_fits WHERE take_id = ?1",
                params![take_id],
                |r| r.get(0),
            )
            .optional()?)
    }
}
