//! Where the measured data sets are (owned by [`bearing_io::data_dir`], which the test kit uses
//! too; re-exported here beside the manifests they hold).

pub use bearing_io::data_dir::{
    default_recordings_dir, lookup_data_dir, shared_data_dir, DataDir, NO_SHARED_ENV,
    RECORDINGS_DIR_ENV,
};
