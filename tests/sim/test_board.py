"""The firmware's model (sim.board): its watchdog, its travel limits and its telemetry."""
from hal.wire import Decoder, Motor, Status, Telemetry, encode
from sim.board import FirmwareModel


def test_firmware_model_watchdog_and_limits():
    fw = FirmwareModel()
    fw.tick(0.0, 512)
    assert not fw.failsafe and fw.duty_bp == 0
    fw.tick(0.51, 512)
    assert fw.failsafe and fw.duty_bp == 10000 and fw.watchdog_trips == 1
    fw.tick(0.6, 922)
    assert fw.duty_bp == 0  # at the high limit: no further out
    fw.receive(b"\x00" + encode(Motor(1, -3000, 0)), 0.62)
    assert not fw.failsafe and fw.duty_bp == -3000
    fw.tick(0.64, 100)
    assert fw.duty_bp == 0  # at the low limit: no further in
    fw.receive(b"\x01\x02\x03\x00", 0.65)
    assert fw.decoder.bad == 1
    out = fw.telemetry(0.66, 101325, 2000)
    frames = Decoder(synced=True).feed(out)
    t = next(f for f in frames if isinstance(f, Telemetry))
    assert t.rx_bad == 1 and t.status & Status.LIMIT_LOW and t.ack_seq == 1
