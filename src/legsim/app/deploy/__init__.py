"""From a tuned controller to the microcontroller: the C export folder (export_c.py), software in
the loop on the host (sil.py), processor in the loop on QEMU's STM32F405 (pil.py) and their
report.md (report.py). docs/deploy.md describes them."""
