//! FMI 3.0: the model description, the library and its function table, instances and their
//! calls, the logger callback.

pub mod instance;
pub mod library;
pub mod logger;
pub mod me_calls;
pub mod model_description;
