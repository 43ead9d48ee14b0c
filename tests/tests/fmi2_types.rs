//! The export layer's own FMI 2.0 C types (`model_description::export::sys`) against the
//! bindings generated from the standard's headers (fmi-sys): same values, sizes and layout, so
//! an FMU built with the layer is called correctly by any importer.

use std::mem::{offset_of, size_of};

use fmi_sys::fmi2 as h;
use model_description::export::sys as own;

#[test]
fn status_type_and_status_kind_values_match_the_headers() {
    assert_eq!(
        [
            own::fmi2Status_fmi2OK,
            own::fmi2Status_fmi2Warning,
            own::fmi2Status_fmi2Discard,
            own::fmi2Status_fmi2Error,
            own::fmi2Status_fmi2Fatal,
            own::fmi2Status_fmi2Pending,
        ],
        [
            h::fmi2Status_fmi2OK,
            h::fmi2Status_fmi2Warning,
            h::fmi2Status_fmi2Discard,
            h::fmi2Status_fmi2Error,
            h::fmi2Status_fmi2Fatal,
            h::fmi2Status_fmi2Pending,
        ]
    );
    assert_eq!(
        [
            own::fmi2Type_fmi2ModelExchange,
            own::fmi2Type_fmi2CoSimulation
        ],
        [h::fmi2Type_fmi2ModelExchange, h::fmi2Type_fmi2CoSimulation]
    );
    assert_eq!(
        [
            own::fmi2StatusKind_fmi2DoStepStatus,
            own::fmi2StatusKind_fmi2PendingStatus,
            own::fmi2StatusKind_fmi2LastSuccessfulTime,
            own::fmi2StatusKind_fmi2Terminated,
        ],
        [
            h::fmi2StatusKind_fmi2DoStepStatus,
            h::fmi2StatusKind_fmi2PendingStatus,
            h::fmi2StatusKind_fmi2LastSuccessfulTime,
            h::fmi2StatusKind_fmi2Terminated,
        ]
    );
}

#[test]
fn scalar_types_and_the_callback_struct_have_the_headers_layout() {
    assert_eq!(size_of::<own::fmi2Status>(), size_of::<h::fmi2Status>());
    assert_eq!(size_of::<own::fmi2Boolean>(), size_of::<h::fmi2Boolean>());
    assert_eq!(size_of::<own::fmi2Integer>(), size_of::<h::fmi2Integer>());
    assert_eq!(
        size_of::<own::fmi2ValueReference>(),
        size_of::<h::fmi2ValueReference>()
    );
    assert_eq!(size_of::<own::fmi2Byte>(), size_of::<h::fmi2Byte>());
    assert_eq!(
        size_of::<own::fmi2CallbackFunctions>(),
        size_of::<h::fmi2CallbackFunctions>()
    );
    macro_rules! same_offset {
        ($($f:ident),*) => {$(
            assert_eq!(
                offset_of!(own::fmi2CallbackFunctions, $f),
                offset_of!(h::fmi2CallbackFunctions, $f),
                stringify!($f)
            );
        )*};
    }
    same_offset!(
        logger,
        allocateMemory,
        freeMemory,
        stepFinished,
        componentEnvironment
    );
}
