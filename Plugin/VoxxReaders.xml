<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="VoxxTIFFStackReader"
                 class="vtkVoxxTIFFStackReader"
                 label="Voxx TIFF Stack Reader">
      <Documentation
        short_help="Reads microscopy TIFF stacks (multipage, series, ImageJ, OME-TIFF) without conversion."
        long_help="Reads a multipage TIFF or a series of TIFF files into image data with one component per channel, in the file's own sample type.">
        Voxx TIFF Stack Reader reads a multipage TIFF, or a group of 2D TIFF files sorted
        naturally (z2 before z10), into image data whose "Intensity" array has one component per
        channel. ImageJ hyperstacks and OME-TIFF give channels, z slices, time steps and the
        physical spacing (micrometres). Sample types are kept (8/16/32-bit integers, float);
        nothing is converted to 8-bit RGBA. Only the requested extent and the enabled channels
        are decoded.
      </Documentation>
      <StringVectorProperty name="FileNames"
                            command="AddFileName"
                            clean_command="RemoveAllFileNames"
                            number_of_elements="1"
                            repeat_command="1"
                            panel_visibility="never">
        <FileListDomain name="files" />
        <Documentation>
          One multipage TIFF, or the TIFF files of a series in order. A single folder name
          reads the TIFF files inside it.
        </Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="NumberOfChannels"
                         command="GetNumberOfChannels"
                         information_only="1">
        <SimpleIntInformationHelper />
        <Documentation>Channels in the file (before channel selection).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ChannelSelection"
                         command="SetChannelEnabled"
                         clean_command="EnableAllChannels"
                         number_of_elements="0"
                         number_of_elements_per_command="2"
                         repeat_command="1">
        <Documentation>
          Pairs (channel, enabled). Channels not listed are read. Example: 1 0 skips channel 1:
          it is neither decoded nor stored. Default: empty (all channels).
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="DataSpacing"
                            command="SetDataSpacing"
                            number_of_elements="3"
                            default_values="0 0 0">
        <Documentation>
          Spacing override (x y z). A value of 0 keeps the file's spacing (ImageJ, OME or
          resolution tags; micrometres). Default: 0 0 0.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ResampleFactors"
                         command="SetResampleFactors"
                         number_of_elements="3"
                         default_values="1 1 1">
        <IntRangeDomain name="range" min="1 1 1" />
        <Documentation>
          Integer downsampling per axis, done while reading (memory follows the output).
          Default: 1 1 1.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ResampleMode"
                         command="SetResampleMode"
                         number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Block mean" />
          <Entry value="1" text="Nearest" />
        </EnumerationDomain>
        <Documentation>How a block becomes one voxel. Default: Block mean.</Documentation>
      </IntVectorProperty>
      <IdTypeVectorProperty name="MemoryLimitMiB"
                            command="SetMemoryLimitMiB"
                            number_of_elements="1"
                            default_values="0"
                            panel_visibility="advanced">
        <Documentation>
          Largest output one update may allocate, in MiB; 0 = 75% of physical memory.
        </Documentation>
      </IdTypeVectorProperty>
      <IntVectorProperty name="FlipY"
                         command="SetFlipY"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          Off (default): file row r is y = r, as ParaView's TIFF Reader and numpy order it.
          On: the first row of a page is the top of the image, so that stacks look as in ImageJ.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="TimestepValues"
                            information_only="1"
                            repeatable="1">
        <TimeStepsInformationHelper />
        <Documentation>Time steps of an ImageJ/OME time series.</Documentation>
      </DoubleVectorProperty>
      <Hints>
        <ReaderFactory extensions="tif tiff btf tf8 ome.tif ome.tiff"
                       file_description="Voxx TIFF Stack" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
