#pragma once
/// \file
/// What the semihosting test images (fw_selftest, fw_finger_check,
/// fw_hand_check, fw_canary) share: semihosted.cpp's C runtime hooks. Each
/// image names itself for the HardFault message:
///   extern "C" const char tendon_fw_image_name[] = "fw_selftest";

extern "C" {
void initialise_monitor_handles();  // newlib's rdimon: stdio over semihosting
extern const char tendon_fw_image_name[];
}
