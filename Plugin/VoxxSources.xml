<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="VoxxNucleiPhantom"
                 class="vtkVoxxPhantomSource"
                 label="Voxx Nuclei Phantom">
      <Documentation
        short_help="Synthetic fluorescence microscopy stack of cell nuclei with ground-truth labels."
        long_help="Generates a noisy multichannel microscopy phantom: ellipsoidal nuclei (stain), their envelope, puncta and cytoplasm, with Poisson and read noise, plus a ground-truth label image.">
        Generates a synthetic fluorescence stack of ellipsoidal nuclei. Channel 0: nuclear stain;
        1: nuclear envelope; 2: puncta; 3: cytoplasm. Noise: Poisson shot noise scaled by
        PeakPhotons plus Gaussian read noise. "Labels" holds the ground truth (0 background,
        1..N nuclei). Spacing is in micrometres.
      </Documentation>
      <IntVectorProperty name="Dimensions" command="SetDimensions" number_of_elements="3"
                         default_values="128 128 48">
        <IntRangeDomain name="range" min="1 1 1" />
        <Documentation>Voxels along x, y, z. Default: 128 128 48.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Spacing" command="SetSpacing" number_of_elements="3"
                            default_values="0.2 0.2 0.5">
        <Documentation>Voxel size in micrometres. Default: 0.2 0.2 0.5.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="NumberOfNuclei" command="SetNumberOfNuclei" number_of_elements="1"
                         default_values="12">
        <IntRangeDomain name="range" min="0" max="1000" />
        <Documentation>Nuclei to place (fewer when they do not fit). Default: 12.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="RadiusRange" command="SetRadiusRange" number_of_elements="2"
                            default_values="2 4">
        <Documentation>Semi-axis range of the nuclei in micrometres. Default: 2 4.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="NumberOfChannels" command="SetNumberOfChannels"
                         number_of_elements="1" default_values="2">
        <IntRangeDomain name="range" min="1" max="4" />
        <Documentation>Channels (1 to 4). Default: 2.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="PeakPhotons" command="SetPeakPhotons" number_of_elements="1"
                            default_values="200">
        <Documentation>
          Photons collected at full signal; lower is noisier; 0 gives a noiseless image.
          Default: 200.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="ReadNoise" command="SetReadNoise" number_of_elements="1"
                            default_values="2">
        <Documentation>Gaussian camera read noise, grey levels. Default: 2.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Background" command="SetBackground" number_of_elements="1"
                            default_values="10">
        <Documentation>Background grey level. Default: 10.</Documentation>
      </DoubleVectorProperty>
      <IdTypeVectorProperty name="Seed" command="SetSeed" number_of_elements="1" default_values="1">
        <Documentation>Random seed: the same seed gives the same stack. Default: 1.</Documentation>
      </IdTypeVectorProperty>
      <IntVectorProperty name="AllowTouching" command="SetAllowTouching" number_of_elements="1"
                         default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>Let nuclei touch and overlap (dense tissue). Default: off.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="GenerateLabels" command="SetGenerateLabels" number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>Add the ground-truth "Labels" array. Default: on.</Documentation>
      </IntVectorProperty>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
